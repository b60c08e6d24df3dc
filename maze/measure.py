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

The checks and figures of a whole board (a :class:`~maze.layout.Maze`: its start, goal and
margins beside its geometry) are :mod:`maze.soundness`.

Conventions (ARCHITECTURE.md): metres, world frame, courses ``(M, 2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from maze.constants import MIN_WALL, STEEL_BALL_DIAMETER  # noqa: F401  (MIN_WALL: importable here)
from maze.geometry import EPS, STEEL_BALL_RADIUS, Geometry, point_segment_distance

BALL_RADIUS = STEEL_BALL_RADIUS  # m: boards are measured for the classic steel ball
BALL_DIAMETER = STEEL_BALL_DIAMETER  # m
COURSE_WALL_MARGIN = 1e-4  # m: a sound course keeps the ball radius plus this from walls
COURSE_HOLE_CLEARANCE = 5e-4  # m: a sound course keeps this outside every hole's edge
HOLE_REACH = 0.03  # m: a hole "beside the route" has its centre within this of the course
MIN_HOLE_GAP = 0.0  # m: least floor between two holes' edges on a sound board (no overlap)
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
