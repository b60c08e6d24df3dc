"""Is a board sound: the checks a board of the suite must pass and the figures its table shows.

Each takes a whole board (:class:`~maze.layout.Maze`: its geometry, start, goal and plan
margins) and measures it exactly with :mod:`maze.measure` (rectangles and discs, never a raster).
"""

from __future__ import annotations

import math

import numpy as np

from maze.geometry import EPS
from maze.layout import Maze
from maze.measure import (
    BALL_DIAMETER,
    BALL_RADIUS,
    COURSE_HOLE_CLEARANCE,
    COURSE_WALL_MARGIN,
    HOLE_REACH,
    MIN_HOLE_GAP,
    MIN_WALL,
    TIGHT,
    TURN_DEG,
    course_length,
    holes_near_turns,
    passages,
    polyline_distance,
    segment_widths,
    turn_angles,
    widths_along,
)


def placed(m: Maze, xy, ball_radius: float = BALL_RADIUS) -> np.ndarray | None:
    """Where the ball goes for a layout's start or goal ``xy``: the point itself if the ball
    fits there with ``ball_radius + 0.1 mm`` from walls, else the nearest point where it does
    (a grid's cell centre may lie closer to a wall than the ball's radius)."""
    return m.geometry.nearest_fit(xy, ball_radius + COURSE_WALL_MARGIN, 0.0)


def same_region(m: Maze, ball_radius: float = BALL_RADIUS) -> bool:
    """Whether the placed start and goal (:func:`placed`) lie in one connected part of the free
    region of a ball keeping ``ball_radius + 0.1 mm`` from walls
    (:meth:`maze.geometry.Geometry.regions`), each within half a cell's diagonal of its mark."""
    import shapely

    if m.start_xy is None or m.goal_xy is None:
        return False
    reach = 0.0 if m.is_board else m.cell_size * math.sqrt(0.5)
    pts = []
    for xy in (m.start_xy, m.goal_xy):
        p = placed(m, xy, ball_radius)
        if p is None or float(np.hypot(*(p - xy))) > reach + EPS:
            return False
        pts.append(shapely.Point(*p))
    for region in m.geometry.regions(ball_radius + COURSE_WALL_MARGIN, 0.0):
        if region.covers(pts[0]):
            return bool(region.covers(pts[1]))
    return False


def board_problems(m: Maze, ball_radius: float = BALL_RADIUS) -> list[str]:
    """What makes a metric board with a course unsound; empty when it is sound.

    The rules: every course waypoint fits the ball (``ball_radius + 0.1 mm`` from walls, not
    over a hole); every course segment keeps that from walls and 0.5 mm outside every hole's
    edge, and also the board's own plan margins (:attr:`maze.layout.Maze.margin` beyond the
    ball's radius, :attr:`maze.layout.Maze.hole_margin`); the start and goal are the course's
    ends; they lie in one connected free region which covers the whole course (measured with
    shapely); every hole lies beside the route (centre within 30 mm of the course), over the
    floor (not under a wall) and overlaps no other hole; walls are at least 4 mm thick.
    """
    import shapely

    g = m.geometry
    c = g.course
    if c is None:
        return [f"{m.name}: no course"]
    out = []
    clr = ball_radius + COURSE_WALL_MARGIN
    out += [f"course[{i}] {np.round(c[i] * 1000, 2).tolist()} mm: the ball does not fit"
            for i in np.flatnonzero(~g.fits(c, clr, 0.0))]
    out += [f"course[{i}] -> course[{i + 1}]: not clear of walls by {clr * 1000:.2f} mm or of "
            f"holes by {COURSE_HOLE_CLEARANCE * 1000:.1f} mm"
            for i in np.flatnonzero(~g.segment_clear(c[:-1], c[1:], clr, COURSE_HOLE_CLEARANCE))]
    plan_c, plan_h = ball_radius + m.margin, m.hole_margin
    out += [f"course[{i}] -> course[{i + 1}]: not clear at the board's plan margins "
            f"({m.margin * 1000:.3g} mm from walls beyond the ball, {plan_h * 1000:.3g} mm "
            f"from holes)"
            for i in np.flatnonzero(~g.segment_clear(c[:-1], c[1:], plan_c, plan_h))]
    for what, p, end in (("start", m.start_xy, c[0]), ("goal", m.goal_xy, c[-1])):
        if p is None or not np.allclose(p, end, atol=1e-9):
            out.append(f"the {what} is not the course's {'first' if what == 'start' else 'last'} "
                       f"waypoint")
    line = shapely.LineString(c)
    home = [r for r in g.regions(clr, 0.0) if r.covers(shapely.Point(*c[0]))]
    if not home:
        out.append("the start lies in no free region")
    elif not home[0].covers(shapely.Point(*c[-1])):
        out.append("the start and the goal lie in different free regions")
    elif not home[0].covers(line):
        out.append("the course leaves the start's free region")
    if len(g.holes):
        d = polyline_distance(g.holes[:, :2], c)
        out += [f"holes[{i}] at {np.round(g.holes[i, :2] * 1000, 2).tolist()} mm is "
                f"{d[i] * 1000:.1f} mm from the course (more than {HOLE_REACH * 1000:g})"
                for i in np.flatnonzero(d > HOLE_REACH + EPS)]
        h = g.holes
        gap = (np.hypot(h[:, None, 0] - h[None, :, 0], h[:, None, 1] - h[None, :, 1])
               - h[:, None, 2] - h[None, :, 2])
        i, j = np.nonzero(np.triu(gap < MIN_HOLE_GAP - EPS, 1))
        out += [f"holes[{a}] and holes[{b}] overlap" for a, b in zip(i, j, strict=True)]
        under = np.flatnonzero(g.wall_distance(h[:, :2]) < h[:, 2] - EPS)
        out += [f"holes[{i}] lies partly under a wall or the frame" for i in under]
    if len(g.walls):
        t = np.minimum(g.walls[:, 2] - g.walls[:, 0], g.walls[:, 3] - g.walls[:, 1])
        out += [f"walls[{i}] is {t[i] * 1000:.2f} mm thick (less than {MIN_WALL * 1000:g})"
                for i in np.flatnonzero(t < MIN_WALL - EPS)]
    return out


def board_figures(m: Maze) -> dict:
    """The figures of a metric board with a course: counts and sizes (mm), the corridors'
    widths across the course (in ball diameters, passages left out), the narrow passages
    (:func:`passages`, 0.5-1 mm wider than the ball) and the tight ones (0.2-0.4 mm a side,
    with the room they leave a side), the holes near turns (:func:`holes_near_turns`), the
    course's length (m) and waypoints."""
    g = m.geometry
    w = g.walls
    thick = np.minimum(w[:, 2] - w[:, 0], w[:, 3] - w[:, 1]) if len(w) else np.zeros(0)
    _, _, width = widths_along(g, g.course)
    seg = segment_widths(g, g.course)
    corridor = seg[np.isfinite(seg) & (seg > TIGHT[1] + EPS)]
    tight = passages(g, g.course, *TIGHT)
    turns = holes_near_turns(g, g.course)
    return {
        "size_mm": [round(v * 1000, 3) for v in g.size],
        "walls": len(w),
        "wall_thickness_mm": [round(float(thick.min()) * 1000, 3),
                              round(float(thick.max()) * 1000, 3)] if len(w) else None,
        "holes": len(g.holes),
        "hole_radius_mm": [round(float(g.holes[:, 2].min()) * 1000, 3),
                           round(float(g.holes[:, 2].max()) * 1000, 3)] if len(g.holes) else None,
        "corridor_d": [round(float(corridor.min()) / BALL_DIAMETER, 3),
                       round(float(corridor.max()) / BALL_DIAMETER, 3)] if len(corridor) else None,
        "holes_near_turns": len(turns),
        "turn_gap_mm": [round(min(t.gap for t in turns) * 1000, 2),
                        round(max(t.gap for t in turns) * 1000, 2)] if turns else None,
        "turns_90": int((turn_angles(g.course) >= TURN_DEG - 1e-6).sum()),
        "narrow_passages_mm": [round(p.width * 1000, 3) for p in passages(g, g.course)],
        "tight_passages": len(tight),
        "tight_room_mm": [round(p.room * 1000, 3) for p in tight],
        "narrowest_mm": round(float(width.min()) * 1000, 3),
        "waypoints": len(g.course),
        "course_m": round(course_length(g.course), 4),
        "margin_mm": round(m.margin * 1000, 3),
        "hole_margin_mm": round(m.hole_margin * 1000, 3),
    }
