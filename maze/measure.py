"""Measuring a metric board: how wide its course runs, where it is tight, where the holes wait.

These are the checks a board of the suite must pass (:func:`board_problems`) and the figures a
table of boards shows (:func:`board_figures`), all measured exactly on the board's geometry
(rectangles and discs), never on a raster:

- :func:`widths_along` and :func:`segment_widths`: the free width across the course (the
  distance to the nearest wall on the left plus that on the right, along the course's normal);
- :func:`passages`: the stretches of the course barely wider than the ball, and the room they
  leave a side;
- :func:`turn_angles` and :func:`holes_near_turns`: the holes that lie just beyond a turn of the
  course, on its outer side, where a ball that overshoots the corner falls in;
- :func:`segment_clearances` and :func:`course_room`: what the course keeps from walls and holes,
  segment by segment, and where it keeps least (the rule that gives a board without margins
  its plan margins, :meth:`maze.layout.Maze.from_geometry`).

Conventions (ARCHITECTURE.md): metres, world frame, courses ``(M, 2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from maze.geometry import EPS, STEEL_BALL_RADIUS, Geometry, point_segment_distance

if TYPE_CHECKING:
    from maze.layout import Maze

BALL_RADIUS = STEEL_BALL_RADIUS  # m: boards are measured for the classic steel ball
BALL_DIAMETER = 2.0 * STEEL_BALL_RADIUS  # m
COURSE_WALL_MARGIN = 1e-4  # m: a sound course keeps the ball radius plus this from walls
COURSE_HOLE_CLEARANCE = 5e-4  # m: a sound course keeps this outside every hole's edge
HOLE_REACH = 0.03  # m: a hole "beside the route" has its centre within this of the course
MIN_HOLE_GAP = 0.0  # m: least floor between two holes' edges on a sound board (no overlap)
MIN_WALL = 0.004  # m: walls at least this thick (a physics step's travel, PHYSICS.md)
NARROW = (0.0132, 0.0137)  # m: a passage 0.5-1 mm wider than the ball
TIGHT = (BALL_DIAMETER + 0.0004, BALL_DIAMETER + 0.0008)  # m: 0.2-0.4 mm a side
TURN_REACH = 0.005  # m: a hole "at a turn" has its edge within this of the turn's corner
TURN_DEG = 90.0  # degrees: the turns that count (90 or more)


# ---------------------------------------------------------------------------- distances
def course_length(course) -> float:
    """Length of a polyline ``(M, 2)``, metres."""
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(c, axis=0).T).sum())


def polyline_distance(points, polyline) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` to a polyline ``(M, 2)``, metres ``(P,)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(polyline, dtype=float).reshape(-1, 2)
    if len(c) == 1:
        return np.hypot(*(p - c[0]).T)
    n, s = len(p), len(c) - 1
    d = point_segment_distance(np.repeat(p, s, axis=0), np.tile(c[:-1], (n, 1)),
                               np.tile(c[1:], (n, 1)))
    return d.reshape(n, s).min(axis=1)


def segment_clearances(g: Geometry, a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
    """Exact smallest distances of segments ``a -> b`` ``(N, 2)`` to the walls and the frame and
    to the holes' edges, and which obstacle is nearest.

    Returns:
        ``(wall, hole, wall_index, hole_index)``: ``(N,)`` metres each (``inf`` where there is
        no such obstacle; 0 where a segment crosses one), and ``(N,)`` int indices: into
        ``g.walls`` (-1 for the frame), into ``g.holes`` then ``g.pits`` (``len(holes) + k``;
        -1 where there are none).
    """
    import shapely

    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    a, b = np.broadcast_arrays(a, b)
    n = len(a)
    hw, hh = g.half
    wall = np.minimum(np.minimum(hw - np.abs(a[:, 0]), hw - np.abs(b[:, 0])),
                      np.minimum(hh - np.abs(a[:, 1]), hh - np.abs(b[:, 1])))
    wall = np.maximum(wall, 0.0)
    wall_i = np.full(n, -1, dtype=np.int64)
    hole = np.full(n, np.inf)
    hole_i = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return wall, hole, wall_i, hole_i
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    for boxes, dist, index, offset in ((g.walls, wall, wall_i, 0),
                                       (g.pits, hole, hole_i, len(g.holes))):
        if not len(boxes):
            continue
        tree = shapely.STRtree(shapely.box(*np.asarray(boxes).T))
        (li, bi), d = tree.query_nearest(lines, return_distance=True, all_matches=False)
        better = d < dist[li]
        dist[li[better]] = d[better]
        index[li[better]] = bi[better] + offset
    if len(g.holes):
        for k, (x, y, r) in enumerate(g.holes):
            d = np.maximum(point_segment_distance(np.broadcast_to([x, y], a.shape), a, b) - r,
                           0.0)
            better = d < hole
            hole[better] = d[better]
            hole_i[better] = k
    return wall, hole, wall_i, hole_i


def ray_distance(g: Geometry, points, directions) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` along unit ``directions`` ``(P, 2)`` to the first
    wall or the frame, metres ``(P,)`` (0 for a point inside a wall). Holes are not walls."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    u = np.asarray(directions, dtype=float).reshape(-1, 2)
    hw, hh = g.half
    with np.errstate(divide="ignore", invalid="ignore"):
        exits = []
        for k, half in ((0, hw), (1, hh)):
            exits.append(np.where(u[:, k] > 0, (half - p[:, k]) / u[:, k],
                                  np.where(u[:, k] < 0, (-half - p[:, k]) / u[:, k], np.inf)))
        best = np.maximum(np.minimum(*exits), 0.0)
        w = g.walls
        if len(w):
            enter, leave = np.full((len(p), len(w)), -np.inf), np.full((len(p), len(w)), np.inf)
            for k in (0, 1):  # the slab test, axis by axis
                pk, uk = p[:, k, None], u[:, k, None]
                lo, hi = w[None, :, k], w[None, :, k + 2]
                t0, t1 = (lo - pk) / uk, (hi - pk) / uk
                inside = (pk >= lo) & (pk <= hi)
                parallel = uk == 0
                enter = np.maximum(enter, np.where(parallel, np.where(inside, -np.inf, np.inf),
                                                   np.minimum(t0, t1)))
                leave = np.minimum(leave, np.where(parallel, np.where(inside, np.inf, -np.inf),
                                                   np.maximum(t0, t1)))
            hit = (enter <= leave) & (leave >= 0)
            best = np.minimum(best, np.where(hit, np.maximum(enter, 0.0), np.inf).min(axis=1))
    return best


# ---------------------------------------------------------------------------- widths
def _samples(course, step: float):
    """Points every ``step`` metres along a course: arc length, points, normals, segment."""
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    s_parts, p_parts, n_parts, i_parts = [], [], [], []
    s0 = 0.0
    for i, (a, b) in enumerate(zip(c[:-1], c[1:], strict=True)):
        d = b - a
        length = float(np.hypot(*d))
        if length == 0.0:
            continue
        k = max(1, math.ceil(length / step))
        t = (np.arange(k) + 0.5) / k
        s_parts.append(s0 + t * length)
        p_parts.append(a + t[:, None] * d)
        n_parts.append(np.repeat([[-d[1] / length, d[0] / length]], k, axis=0))
        i_parts.append(np.full(k, i))
        s0 += length
    if not p_parts:
        z = np.zeros((0, 2))
        return np.zeros(0), z, z, np.zeros(0, dtype=int)
    return (np.concatenate(s_parts), np.vstack(p_parts), np.vstack(n_parts),
            np.concatenate(i_parts))


def widths_along(g: Geometry, course, step: float = 2.5e-4):
    """The free width across a course, sampled every ``step`` metres along it.

    At each sample the width is the exact distance to the nearest wall (or the frame) on the
    left plus that on the right, along the normal of the course's segment.

    Returns:
        ``(s, xy, width)``: arc length ``(P,)`` metres, points ``(P, 2)``, widths ``(P,)`` m.
    """
    s, p, n, _ = _samples(course, step)
    return s, p, ray_distance(g, p, n) + ray_distance(g, p, -n)


def segment_widths(g: Geometry, course, step: float = 2.5e-4) -> np.ndarray:
    """The narrowest free width across each segment of a course (:func:`widths_along`),
    metres ``(M - 1,)`` (``nan`` for a segment of zero length).

    On a board whose course runs through corridors, a segment's narrowest width is the width
    of the corridor it runs in (where it passes between two walls), or of a passage in it.
    """
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    _, p, n, seg = _samples(c, step)
    w = ray_distance(g, p, n) + ray_distance(g, p, -n)
    out = np.full(max(len(c) - 1, 0), np.nan)
    if len(seg):
        np.fmin.at(out, seg, w)
    return out


@dataclass(frozen=True)
class Passage:
    """A stretch of a course where the free width across it lies in a given band.

    Attributes:
        start: arc length where it begins, metres along the course.
        end: arc length where it ends, metres.
        width: the narrowest width across the course in it, metres.
        xy: ``(x, y)`` of the narrowest sample, metres.
        room: what the course itself leaves there between the ball (radius ``BALL_RADIUS``)
            and the nearest wall, metres (``(width - ball diameter) / 2`` on a centred course).
        segment: the index of the course segment holding the narrowest sample.
    """

    start: float
    end: float
    width: float
    xy: tuple[float, float]
    room: float = math.nan
    segment: int = -1


def passages(g: Geometry, course, lo: float = NARROW[0], hi: float = NARROW[1],
             step: float = 2.5e-4, ball_radius: float = BALL_RADIUS) -> list[Passage]:
    """The stretches of ``course`` whose width across (:func:`widths_along`) lies in
    ``[lo, hi]`` metres (default: 0.5-1 mm wider than the steel ball), in course order."""
    s, p, n, seg = _samples(course, step)
    left, right = ray_distance(g, p, n), ray_distance(g, p, -n)
    w = left + right
    idx = np.flatnonzero((w >= lo - EPS) & (w <= hi + EPS))
    out = []
    if len(idx):
        for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
            j = run[np.argmin(w[run])]
            room = float(np.minimum(left[run], right[run]).min()) - ball_radius
            out.append(Passage(float(s[run[0]]), float(s[run[-1]]), float(w[j]),
                               (float(p[j, 0]), float(p[j, 1])), room, int(seg[j])))
    return out


# ---------------------------------------------------------------------------- turns and holes
def turn_angles(course) -> np.ndarray:
    """How far the course turns at each waypoint, degrees ``(M,)``: 0 where it runs straight
    on (and at both ends), 90 at a right-angled corner, 180 where it doubles back."""
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    out = np.zeros(len(c))
    if len(c) < 3:
        return out
    d_in, d_out = c[1:-1] - c[:-2], c[2:] - c[1:-1]
    n_in, n_out = np.hypot(*d_in.T), np.hypot(*d_out.T)
    ok = (n_in > 0) & (n_out > 0)
    cos = np.where(ok, (d_in * d_out).sum(axis=1) / np.where(ok, n_in * n_out, 1.0), 1.0)
    out[1:-1] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


@dataclass(frozen=True)
class TurnHole:
    """A hole just beyond a turn of the course, on the turn's outer side.

    Attributes:
        hole: index into the board's ``holes``.
        waypoint: the course waypoint (the turn's corner) it lies beyond.
        turn_deg: how far the course turns there, degrees.
        gap: from the corner to the hole's edge, metres (how far a ball may overshoot).
        angle_deg: where the hole lies, seen from the corner: 0 straight on in the direction
            the course came from, 45 on the bisector of the turn's outer side.
    """

    hole: int
    waypoint: int
    turn_deg: float
    gap: float
    angle_deg: float


def holes_near_turns(g: Geometry, course, reach: float = TURN_REACH,
                     min_turn: float = TURN_DEG) -> list[TurnHole]:
    """The holes whose edge lies within ``reach`` metres of the course at a turn of at least
    ``min_turn`` degrees, on the turn's outer side, in hole order.

    A hole counts for the turn at waypoint ``k`` (corner ``C``, unit directions ``d_in`` into
    and ``d_out`` out of it) when the corner is its nearest point of the whole course, its
    edge is within ``reach`` of ``C``, and its centre ``h`` lies beyond the corner on the outer
    side: ``(h - C) . d_in > 0`` and ``(h - C) . d_out <= 0``. That is where a ball that does
    not turn in time goes.
    """
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    out: list[TurnHole] = []
    if len(c) < 3 or not len(g.holes):
        return out
    turn = turn_angles(c)
    corners = np.flatnonzero(turn >= min_turn - 1e-6)
    if not len(corners):
        return out
    near = polyline_distance(g.holes[:, :2], c)
    for i, (x, y, r) in enumerate(g.holes):
        v = np.array([x, y]) - c[corners]
        dist = np.hypot(*v.T)
        k = int(np.argmin(dist))
        w = int(corners[k])
        if dist[k] > near[i] + 1e-9 or dist[k] - r > reach + EPS:
            continue
        d_in = c[w] - c[w - 1]
        d_out = c[w + 1] - c[w]
        d_in, d_out = d_in / np.hypot(*d_in), d_out / np.hypot(*d_out)
        ahead, back = float(v[k] @ d_in), float(v[k] @ d_out)
        if ahead <= 0 or back > EPS:
            continue
        angle = math.degrees(math.atan2(-back, ahead))
        out.append(TurnHole(i, w, float(turn[w]), float(dist[k] - r), angle))
    return out


# ---------------------------------------------------------------------------- the course's room
@dataclass(frozen=True)
class CourseRoom:
    """What a course keeps from walls and holes, and where it keeps least.

    Attributes:
        wall: ``(M - 1,)`` each segment's least distance to a wall or the frame, metres.
        hole: ``(M - 1,)`` each segment's least distance to a hole's edge, metres (inf: none).
        wall_index: ``(M - 1,)`` the nearest wall of each segment (-1: the frame).
        hole_index: ``(M - 1,)`` the nearest hole of each segment (-1: none).
        ball_radius: the ball it was measured for, metres.
    """

    wall: np.ndarray
    hole: np.ndarray
    wall_index: np.ndarray
    hole_index: np.ndarray
    ball_radius: float

    def blocked(self) -> np.ndarray:
        """Indices of the segments the ball cannot follow at all (it would touch a wall or
        cross a hole's disc)."""
        return np.flatnonzero((self.wall < self.ball_radius - EPS) | (self.hole <= 0.0))

    def tightest(self) -> int | None:
        """The open segment that keeps least room from a wall beyond the ball's radius, or
        None when no segment is open."""
        ok = np.ones(len(self.wall), dtype=bool)
        ok[self.blocked()] = False
        if not ok.any():
            return None
        return int(np.flatnonzero(ok)[np.argmin(self.wall[ok])])

    def tightest_hole(self) -> int | None:
        """The open segment that passes closest to a hole's edge, or None."""
        ok = np.isfinite(self.hole)
        ok[self.blocked()] = False
        if not ok.any():
            return None
        return int(np.flatnonzero(ok)[np.argmin(self.hole[ok])])


def course_room(g: Geometry, course=None, ball_radius: float = BALL_RADIUS) -> CourseRoom:
    """The exact room of every segment of ``course`` (default: the board's own), see
    :class:`CourseRoom`."""
    c = np.asarray(g.course if course is None else course, dtype=float).reshape(-1, 2)
    wall, hole, wi, hi = segment_clearances(g, c[:-1], c[1:])
    return CourseRoom(wall, hole, wi, hi, float(ball_radius))


# ---------------------------------------------------------------------------- a sound board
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
