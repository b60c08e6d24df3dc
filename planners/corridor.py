"""Safe corridors: the sequence of convex free regions a plan passes through.

A plan is a polyline that keeps two clearances (``clearance`` from walls and the frame,
``hole_clearance`` outside every hole). Its *corridor* is a sequence of convex polygons
``R_0, ..., R_{n-1}``, each given by half-planes ``A x <= b``, such that

- every point of ``R_i`` keeps both clearances exactly (each region is *free*);
- ``R_i`` holds a piece of the plan (vertices ``i0 .. i1``), consecutive pieces share a vertex,
  so consecutive regions overlap (at least at that vertex; in practice in an area around it);
- the pieces cover the plan from its first free point to its last.

A controller that keeps every predicted position of the ball inside the region of its step (a
few linear rows per step, exact and hard) can never be pushed over a hole that lies outside the
corridor, however the tracking errs: it brakes before a turn rather than after.

How a region is made (the idea of the *safe flight corridors* of Liu et al., 2017, on the
exact geometry of a board): consecutive segments of the plan are merged while the convex hull of
their vertices keeps the clearances; around each such piece a box ``reach`` metres larger on
every side (clipped to the frame shrunk by ``clearance``) is cut, nearest obstacle first, by one
half-plane per obstacle that still reaches into it. Every obstacle grown by its clearance is
convex (a wall or square hole: a rounded rectangle; a round hole: a disc), so the half-plane
through the grown obstacle's point nearest to the piece, normal to the shortest line between
them, holds the whole piece and none of the grown obstacle. On a board of axis-aligned walls
with axis-aligned pieces the cuts are axis-aligned: the region is the rectangle of the convex
decomposition (:mod:`planners.regions`) grown to the walls, four half-planes; a diagonal piece
past a wall's rounded corner gets the corner's tangent as a fifth.

Every region is checked with the exact engine (polygon-rectangle and polygon-disc distances in
GEOS) before it is returned; a plan segment that breaks a clearance is refused by name
(:class:`CorridorError`), never bridged silently.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from maze.geometry import EPS

logger = logging.getLogger(__name__)

DEFAULT_REACH = 0.04  # m a region may extend beyond its piece of the plan on every side
DEFAULT_PIECE = 0.015  # m: longest piece of the plan one region holds (longer segments split)
NARROW = 0.002  # m: a region narrower than this across its piece is split around the tight spot
MIN_PIECE = 0.002  # m: ... down to pieces this long
EXTENT, WALL, HOLE = 0, 1, 2  # what a region's side keeps the ball from (the frame is a wall)


class CorridorError(ValueError):
    """A plan the corridor cannot hold (a segment through a wall or over a hole, ...)."""


@dataclass(frozen=True)
class Region:
    """A convex free region: the polygon ``{x : A x <= b}``.

    Attributes:
        A: ``(m, 2)`` unit outward normals of its sides.
        b: ``(m,)`` offsets, metres.
        kind: ``(m,)`` int: what each side keeps the ball from (:data:`WALL` a wall or the
            frame, :data:`HOLE` a hole, :data:`EXTENT` nothing: the region's own reach, beyond
            which other obstacles may lie).
        vertices: ``(V, 2)`` the polygon's corners, counter-clockwise, metres.
        piece: ``(i0, i1)`` the plan's vertices it holds (and the segments between them).
    """

    A: np.ndarray
    b: np.ndarray
    kind: np.ndarray
    vertices: np.ndarray
    piece: tuple[int, int]

    def slack(self, xy) -> np.ndarray:
        """``min_rows (b - A x)`` at point(s) ``(..., 2)``: >= 0 inside, metres."""
        xy = np.asarray(xy, dtype=float)
        return (self.b - xy[..., None, :] @ self.A.T).min(axis=-1).reshape(xy.shape[:-1])

    def contains(self, xy, tol: float = EPS) -> np.ndarray:
        """Whether point(s) ``(..., 2)`` lie in the region (within ``tol`` metres)."""
        return self.slack(xy) >= -tol

    @property
    def area(self) -> float:
        """Area of the polygon, m^2."""
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    def relaxed(self, wall: float = 0.0, hole: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` with the sides facing walls moved out by ``wall`` and those facing holes by
        ``hole`` metres: the same region for clearances that much smaller (still exact: a
        half-plane tangent to an obstacle grown by ``c`` moved by ``d`` is tangent to it grown
        by ``c - d``)."""
        b = self.b + np.where(self.kind == WALL, wall, 0.0) + np.where(self.kind == HOLE, hole,
                                                                        0.0)
        return self.A, b


@dataclass
class Corridor:
    """The regions a plan passes through, in order (see the module docstring).

    Attributes:
        path: ``(K, 2)`` the plan, metres.
        regions: the regions, in order along the plan.
        clearance: metres every region keeps from walls and the frame.
        hole_clearance: metres every region keeps outside the holes.
        first: index of the first plan vertex the corridor holds (1 when the start lies in the
            clearance band, outside every region; else 0).
        last: index of the last plan vertex it holds.
        problems: what the corridor could not hold, named (a start or goal outside it).
    """

    path: np.ndarray
    regions: list[Region]
    clearance: float
    hole_clearance: float
    first: int = 0
    last: int = -1
    problems: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.regions)

    def __getitem__(self, i: int) -> Region:
        return self.regions[i]

    @property
    def vertex_region(self) -> np.ndarray:
        """``(K,)`` the first region holding each plan vertex (-1 outside the corridor)."""
        out = np.full(len(self.path), -1, dtype=np.int64)
        for j in range(len(self.regions) - 1, -1, -1):
            i0, i1 = self.regions[j].piece
            out[i0:i1 + 1] = j
        return out

    @property
    def arc(self) -> np.ndarray:
        """``(K,)`` arc length of each plan vertex, metres."""
        return np.r_[0.0, np.cumsum(np.hypot(*np.diff(self.path, axis=0).T))]

    def region_at(self, s) -> np.ndarray:
        """The region whose piece of the plan holds arc length(s) ``s`` (metres along
        :attr:`path`; before the first piece the first region, after the last the last)."""
        starts = self.arc[[r.piece[0] for r in self.regions]]
        j = np.searchsorted(starts, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(j, 0, len(self.regions) - 1)

    def locate(self, xy, first: int = 0, last: int | None = None, tol: float = EPS) -> int:
        """The last region in ``first .. last`` holding point ``xy`` (the farthest along the
        plan), or -1 when none does."""
        last = len(self.regions) - 1 if last is None else min(last, len(self.regions) - 1)
        for j in range(last, max(first, 0) - 1, -1):
            if self.regions[j].contains(xy, tol):
                return j
        return -1

    def covers(self, points, tol: float = EPS) -> np.ndarray:
        """Whether each point ``(N, 2)`` lies in some region."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        ok = np.zeros(len(pts), dtype=bool)
        for r in self.regions:
            ok |= r.contains(pts, tol)
        return ok

    def overlap_areas(self) -> np.ndarray:
        """``(n - 1,)`` area shared by each pair of consecutive regions, m^2."""
        import shapely

        polys = [shapely.Polygon(r.vertices) for r in self.regions]
        return np.array([polys[i].intersection(polys[i + 1]).area
                         for i in range(len(polys) - 1)])

    def check(self, geometry) -> None:
        """Verify every region with the exact engine.

        Raises:
            CorridorError: a region comes closer than the clearances to a wall, the frame or a
                hole (naming the region and by how much).
        """
        for j, r in enumerate(self.regions):
            gap = free_gap(geometry, r.vertices, self.clearance, self.hole_clearance)
            if gap < -1e-8:
                raise CorridorError(f"corridor region {j} comes {-gap * 1000:.4f} mm inside a "
                                    f"clearance")


# ---------------------------------------------------------------------- construction
def _obstacles(geometry, clearance: float, hole_clearance: float):
    """Cores of every obstacle (shapely geometries), how far each is grown, their kind, and
    their bounding boxes ``(N, 4)``."""
    import shapely

    g = geometry
    cores, grow, kind, boxes = [], [], [], []
    if len(g.walls):
        cores.append(shapely.box(*g.walls.T))
        grow.append(np.full(len(g.walls), clearance))
        kind.append(np.full(len(g.walls), WALL))
        boxes.append(g.walls)
    if len(g.pits):
        cores.append(shapely.box(*g.pits.T))
        grow.append(np.full(len(g.pits), hole_clearance))
        kind.append(np.full(len(g.pits), HOLE))
        boxes.append(g.pits)
    if len(g.holes):
        cores.append(shapely.points(g.holes[:, :2]))
        grow.append(g.holes[:, 2] + hole_clearance)
        kind.append(np.full(len(g.holes), HOLE))
        boxes.append(np.column_stack([g.holes[:, :2], g.holes[:, :2]]))
    if not cores:
        return (np.zeros(0, dtype=object), np.zeros(0), np.zeros(0, dtype=np.int64),
                np.zeros((0, 4)))
    return (np.concatenate(cores), np.concatenate(grow), np.concatenate(kind),
            np.vstack(boxes))


def free_gap(geometry, polygon_xy: np.ndarray, clearance: float, hole_clearance: float
             ) -> float:
    """The smallest ``distance - clearance`` of a convex polygon (its ``(V, 2)`` corners) to
    the walls, the frame and the holes, metres: >= 0 when every point of it keeps both
    clearances (exact, GEOS distances)."""
    import shapely

    pts = np.asarray(polygon_xy, dtype=float).reshape(-1, 2)
    hw, hh = geometry.half
    gap = float(min((hw - np.abs(pts[:, 0])).min(), (hh - np.abs(pts[:, 1])).min()) - clearance)
    cores, grow, _, boxes = _obstacles(geometry, clearance, hole_clearance)
    if not len(cores):
        return gap
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    near = ((boxes[:, 0] - grow <= hi[0]) & (boxes[:, 2] + grow >= lo[0])
            & (boxes[:, 1] - grow <= hi[1]) & (boxes[:, 3] + grow >= lo[1]))
    if not near.any():
        return gap
    shape = _shape(pts)
    d = shapely.distance(shape, cores[near]) - grow[near]
    return min(gap, float(d.min()))


def _shape(pts: np.ndarray):
    """A shapely point, segment or polygon: the convex hull of ``pts``."""
    import shapely

    return shapely.MultiPoint(pts).convex_hull


@njit(cache=True)
def _clip(poly: np.ndarray, n: np.ndarray, d: float) -> np.ndarray:
    """A convex polygon ``(V, 2)`` (counter-clockwise) cut to ``n . x <= d`` (compiled)."""
    m = len(poly)
    out = np.empty((2 * m + 1, 2))
    k = 0
    for i in range(m):
        j = (i + 1) % m
        sp = poly[i, 0] * n[0] + poly[i, 1] * n[1] - d
        sq = poly[j, 0] * n[0] + poly[j, 1] * n[1] - d
        if sp <= 0:
            out[k] = poly[i]
            k += 1
        if (sp < 0 < sq) or (sq < 0 < sp):
            t = sp / (sp - sq)
            out[k, 0] = poly[i, 0] + t * (poly[j, 0] - poly[i, 0])
            out[k, 1] = poly[i, 1] + t * (poly[j, 1] - poly[i, 1])
            k += 1
    return out[:k].copy()


@njit(cache=True)
def _area(poly: np.ndarray) -> float:
    """Area of a polygon ``(V, 2)`` (counter-clockwise positive), compiled."""
    m = len(poly)
    if m < 3:
        return 0.0
    acc = 0.0
    for i in range(m):
        j = (i + 1) % m
        acc += poly[i, 0] * poly[j, 1] - poly[j, 0] * poly[i, 1]
    return 0.5 * acc


def _region(geometry, hull_pts: np.ndarray, piece: tuple[int, int], clearance: float,
            hole_clearance: float, reach: float, obstacles) -> Region:
    """The region around one piece of the plan (module docstring)."""
    import shapely

    cores, grow, kinds, boxes = obstacles
    hw, hh = geometry.half
    lo = np.maximum(hull_pts.min(axis=0) - reach, (-hw + clearance, -hh + clearance))
    hi = np.minimum(hull_pts.max(axis=0) + reach, (hw - clearance, hh - clearance))
    A = [np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]),
         np.array([0.0, -1.0])]
    b = [hi[0], -lo[0], hi[1], -lo[1]]
    edge = (hw - clearance, hw - clearance, hh - clearance, hh - clearance)
    kind = [WALL if abs(v - e) <= 1e-12 else EXTENT for v, e in zip(b, edge, strict=True)]
    poly = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    if len(cores):
        near = np.flatnonzero((boxes[:, 0] - grow < hi[0]) & (boxes[:, 2] + grow > lo[0])
                              & (boxes[:, 1] - grow < hi[1]) & (boxes[:, 3] + grow > lo[1]))
        if len(near):
            hull = _shape(hull_pts)
            dist = shapely.distance(hull, cores[near])
            order = near[np.argsort(dist - grow[near], kind="stable")]
            lines = shapely.get_coordinates(shapely.shortest_line(hull, cores[order])).reshape(
                -1, 2, 2)
            axis = _principal(hull_pts)
            for k, o in enumerate(order):
                core_poly = shapely.Polygon(poly) if len(poly) >= 3 else None
                if core_poly is None or shapely.distance(core_poly, cores[o]) >= grow[o] - EPS:
                    continue  # cut off already by the nearer ones
                q, c = lines[k, 0], lines[k, 1]  # on the hull, on the obstacle's core
                d = float(np.hypot(*(q - c)))
                if d < grow[o] - 1e-9:
                    raise CorridorError(f"plan vertices {piece[0]}-{piece[1]} come "
                                        f"{(grow[o] - d) * 1000:.4f} mm inside a clearance")
                n, off, poly = _best_cut(poly, hull_pts, (c - q) / d, axis, boxes[o],
                                         float(grow[o]))
                A.append(n)
                b.append(off)
                kind.append(int(kinds[o]))
    A, b, kind = np.array(A), np.array(b), np.array(kind, dtype=np.int64)
    # keep the sides that bound the polygon
    if len(poly) >= 3:
        on = np.abs(poly @ A.T - b) <= 1e-9  # (V, m): vertex on side
        used = on.sum(axis=0) >= 2
        A, b, kind = A[used], b[used], kind[used]
    return Region(A, b, kind, poly, piece)


def _principal(pts: np.ndarray) -> np.ndarray:
    """Unit direction of a piece of the plan (first to last point; x for a single point)."""
    d = pts[-1] - pts[0]
    n = float(np.hypot(*d))
    return d / n if n > 1e-12 else np.array([1.0, 0.0])


def _best_cut(poly: np.ndarray, piece: np.ndarray, nearest: np.ndarray, axis: np.ndarray,
              box: np.ndarray, grow: float) -> tuple[np.ndarray, float, np.ndarray]:
    """The side that keeps an obstacle out of a region and leaves it the most area.

    Any unit normal ``a`` gives an exact side ``a . x <= b`` with ``b`` the smallest ``a . x``
    over the grown obstacle (its core's corners, less ``grow``): the grown obstacle lies on
    the far side whatever ``a`` is. Candidates: the normal along the shortest line from the
    piece to the obstacle (it always holds the piece), the axes, and the normals across and
    along the piece, towards the obstacle, and halfway between those and the first; among
    those that hold the whole piece, the one that cuts the least of the region is taken.

    Args:
        poly: ``(V, 2)`` the region so far.
        piece: ``(P, 2)`` the points of the plan it must hold.
        nearest: unit vector from the piece to the obstacle's core, along their shortest line.
        axis: unit direction of the piece.
        box: ``(4,)`` the obstacle's core as a box (a point: a degenerate box).
        grow: the obstacle's clearance, metres.

    Returns:
        ``(normal, offset, clipped polygon)``.
    """
    corners = np.array([[box[0], box[1]], [box[2], box[1]], [box[0], box[3]], [box[2], box[3]]])
    across = np.array([-axis[1], axis[0]])
    cands = [nearest]
    for base in (np.array([1.0, 0.0]), np.array([0.0, 1.0]), across, axis):
        base = base if base @ nearest >= 0 else -base
        cands.append(base)
        mid = base + nearest
        if np.hypot(*mid) > 1e-9:
            cands.append(mid / np.hypot(*mid))
    best = None
    for a in cands:
        off = float((corners @ a).min()) - grow
        if float((piece @ a).max()) > off + 1e-12:
            continue  # would cut the piece
        clipped = _clip(poly, np.ascontiguousarray(a), off)
        area = _area(clipped)
        if best is None or area > best[3] + 1e-15:
            best = (a, off, clipped, area)
    return best[0], best[1], best[2]


def build_corridor(geometry, path, clearance: float, hole_clearance: float,
                   reach: float = DEFAULT_REACH, piece: float = DEFAULT_PIECE,
                   merge: bool = True) -> Corridor:
    """The corridor of a plan (module docstring).

    Args:
        geometry: the board (a :class:`maze.geometry.Geometry`).
        path: ``(K, 2)`` the plan, metres (K >= 2).
        clearance: metres the regions keep from walls and the frame.
        hole_clearance: metres they keep outside the holes.
        reach: metres a region may extend beyond its piece of the plan on every side.
        piece: the longest piece of the plan one region holds, metres: longer segments are
            split (the corridor's :attr:`Corridor.path` has the extra vertices), so that a
            passage that is tight at one point narrows only the regions near it.
        merge: merge consecutive segments into one region while their hull keeps the
            clearances and their length stays within ``piece`` (False: one region per
            segment).

    Returns:
        A :class:`Corridor`; a start (goal) in the clearance band, which no free region can
        hold, is left out (``first`` = 1, ``last`` = K - 2) and named in ``problems``.

    Raises:
        CorridorError: a path that is not ``(K >= 2, 2)`` finite, or an inner segment that
            breaks a clearance (naming the segment and the clearance).
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.isfinite(p).all():
        raise CorridorError(f"a corridor needs a (K >= 2, 2) path of finite metres, got shape "
                            f"{p.shape}")
    for what, v in (("reach", reach), ("piece", piece)):
        if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
            raise CorridorError(f"{what} must be a positive number of metres, got {v!r}")
    keep = np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 1e-12]
    p = p[keep] if keep.sum() >= 2 else p[[0, -1]]
    g, c, hc = geometry, float(clearance), float(hole_clearance)
    problems = []
    fits = g.fits(p, c, hc)
    first, last = 0, len(p) - 1
    if not fits[0] and len(p) > 2:
        first = 1
        problems.append(f"start ({p[0, 0]:.4f}, {p[0, 1]:.4f}) m lies in the clearance band "
                        f"({float(g.wall_distance(p[0])) * 1000:.2f} mm from a wall, "
                        f"{min(float(g.hole_distance(p[0])), 1.0) * 1000:.2f} mm from a hole): "
                        f"outside every corridor region")
    if not fits[-1] and len(p) - 2 > first:
        last = len(p) - 2
        problems.append(f"goal ({p[-1, 0]:.4f}, {p[-1, 1]:.4f}) m lies in the clearance band: "
                        f"outside every corridor region")
    inner = p[first:last + 1]
    if not g.fits(inner, c, hc).all():
        i = first + int(np.flatnonzero(~g.fits(inner, c, hc))[0])
        raise CorridorError(f"plan vertex {i} ({p[i, 0]:.4f}, {p[i, 1]:.4f}) m breaks a "
                            f"clearance ({c * 1000:.3f} mm from walls, {hc * 1000:.3f} mm outside "
                            f"holes): no free region holds it")
    clear = g.segment_clear(inner[:-1], inner[1:], c, hc)
    if not np.all(clear):
        i = first + int(np.flatnonzero(~np.atleast_1d(clear))[0])
        raise CorridorError(f"plan segment {i} ({i} -> {i + 1}) breaks a clearance "
                            f"({c * 1000:.3f} mm from walls, {hc * 1000:.3f} mm outside holes): "
                            f"it passes through a wall or over a hole")
    p, first, last = _split(p, first, last, float(piece))
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    obstacles = _obstacles(g, c, hc)
    pieces: list[tuple[np.ndarray, Region]] = []  # each piece's points and region
    i0 = first
    while i0 < last:
        i1 = i0 + 1
        while (merge and i1 < last and arc[i1 + 1] - arc[i0] <= piece + 1e-12
               and free_gap(g, p[i0:i1 + 2], c, hc) >= -EPS):
            i1 += 1
        pieces += _narrow_split(g, p[i0:i1 + 1], c, hc, reach, obstacles)
        i0 = i1
    if not pieces:  # a single free point
        pieces.append((p[first:first + 1], _region(g, p[first:first + 1], (0, 0), c, hc, reach,
                                                   obstacles)))
    # the corridor's path: the start outside it, the pieces (sharing their ends), the goal
    out = [p[:first]]
    regions = []
    k = first
    for n, (pts, reg) in enumerate(pieces):
        out.append(pts if n == 0 else pts[1:])
        regions.append(Region(reg.A, reg.b, reg.kind, reg.vertices, (k, k + len(pts) - 1)))
        k += len(pts) - 1
    new_last = k
    out.append(p[last + 1:])
    return Corridor(np.vstack(out), regions, c, hc, first, new_last, problems)


def _width(reg: Region, pts: np.ndarray, samples: int = 5) -> float:
    """The region's narrowest chord across its piece (normal to the piece's direction,
    through points along it), metres."""
    axis = _principal(pts)
    w = np.array([-axis[1], axis[0]])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    cum = np.r_[0.0, np.cumsum(seg)]
    t = np.linspace(0.0, cum[-1], samples)
    q = np.stack([np.interp(t, cum, pts[:, 0]), np.interp(t, cum, pts[:, 1])], axis=1)
    aw = reg.A @ w
    room = reg.b[None, :] - q @ reg.A.T  # (samples, m) >= 0 inside
    with np.errstate(divide="ignore"):
        up = np.where(aw > 1e-12, room / np.where(aw > 1e-12, aw, 1.0), np.inf).min(axis=1)
        down = np.where(aw < -1e-12, room / np.where(aw < -1e-12, -aw, 1.0), np.inf).min(axis=1)
    return float((up + down).min())


def _narrow_split(geometry, pts: np.ndarray, clearance: float, hole_clearance: float,
                  reach: float, obstacles, depth: int = 0) -> list[tuple[np.ndarray, Region]]:
    """The region of a piece, or, where it comes out narrower than :data:`NARROW` across (a
    passage that is tight at one point makes the whole region containing the piece that
    thin), the regions of its two halves, recursively down to :data:`MIN_PIECE`: the thin
    region then covers only the tight spot."""
    reg = _region(geometry, pts, (0, len(pts) - 1), clearance, hole_clearance, reach, obstacles)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    length = float(seg.sum())
    if length < 2 * MIN_PIECE or depth > 8 or _width(reg, pts) >= NARROW:
        return [(pts, reg)]
    cum = np.r_[0.0, np.cumsum(seg)]
    half = 0.5 * length
    i = int(np.searchsorted(cum, half))  # first vertex at or beyond the middle
    if abs(cum[i] - half) < 1e-9 and 0 < i < len(pts) - 1:
        a, b = pts[:i + 1], pts[i:]
    else:
        t = (half - cum[i - 1]) / max(seg[i - 1], 1e-15)
        mid = pts[i - 1] + t * (pts[i] - pts[i - 1])
        a, b = np.vstack([pts[:i], mid]), np.vstack([mid, pts[i:]])
    return (_narrow_split(geometry, a, clearance, hole_clearance, reach, obstacles, depth + 1)
            + _narrow_split(geometry, b, clearance, hole_clearance, reach, obstacles, depth + 1))


def _split(p: np.ndarray, first: int, last: int, piece: float
           ) -> tuple[np.ndarray, int, int]:
    """The path with the segments between vertices ``first`` and ``last`` split into equal
    parts of at most ``piece`` metres; the new indices of ``first`` and ``last``."""
    out = [p[:first + 1]]
    for i in range(first, last):
        n = max(int(np.ceil(np.hypot(*(p[i + 1] - p[i])) / piece - 1e-9)), 1)
        t = np.arange(1, n + 1)[:, None] / n
        out.append(p[i] + t * (p[i + 1] - p[i]))
    new_last = sum(len(o) for o in out) - 1
    out.append(p[last + 1:])
    return np.vstack(out), first, new_last


def corridor_of(graph, path, reach: float = DEFAULT_REACH) -> Corridor:
    """The corridor of a plan of ``graph`` (a :class:`planners.WaypointGraph`), at its C-space's
    clearances."""
    cs = graph.cspace
    return build_corridor(cs.geometry, path, cs.clearance, cs.hole_clearance, reach)
