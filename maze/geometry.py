"""The metric board: playing area, wall rectangles, holes and course, in metres.

This is the one world model of the project. A real labyrinth is described directly in metres
(:meth:`maze.layout.Maze.from_geometry`); a grid layout is converted to the same description
(:meth:`Geometry.from_grid`: merged wall rectangles, hole cells as square holes). Physics, the
env, the planners, the controllers and the pictures all read it, and all of them ask it the same
questions through one exact engine:

- how far a point is from the nearest wall (or the board's frame) and from the nearest hole;
- whether a ball centre keeping given clearances fits at a point (:meth:`Geometry.fits`);
- whether a ball centre can travel a straight segment keeping them (:meth:`Geometry.segment_clear`).

Answers are exact for the geometry (rectangles and discs), not for a raster of it: where a ball has
a fraction of a millimetre to spare, a raster decides wrongly. Wall queries run in GEOS through
shapely 2 (vectorised; an STR-tree prefilters the rectangles near each segment, then
``dwithin`` measures the true segment-rectangle distance); disc holes are checked with the exact
point-segment distance in numpy. Rasters (:class:`Raster`) exist only as working surfaces
(pictures, connected regions, image-based planners); each pixel is judged at its centre by the
same exact engine.

Two clearances (see the README, "Clearances"): a ball touches a wall once its centre comes within
its radius of it, but falls into a hole only once its centre is over the hole. So ``clearance`` is
the distance the centre keeps from walls and the frame, and ``hole_clearance`` the distance it
keeps *outside* every hole's edge.

Conventions (ARCHITECTURE.md): world frame in metres, origin at the playing area's centre, ``+x``
right, ``+y`` up; walls ``(x_min, y_min, x_max, y_max)``; disc holes ``(x, y, radius)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from maze.constants import (  # noqa: F401  (re-exported: older imports name them here)
    DEFAULT_HOLE_CLEARANCE,
    DEFAULT_MARGIN,
    FRAME_THICKNESS,
    STEEL_BALL_RADIUS,
)

EPS = 1e-9  # m: geometric tolerance of the exact tests (far below any physical size)


class LayoutError(ValueError):
    """A layout or board (text, array, image, YAML or geometry) that cannot be a maze."""


def default_clearance(ball_radius: float = STEEL_BALL_RADIUS, margin: float | None = None
                      ) -> float:
    """The wall clearance a plan keeps by default: the ball's radius plus a margin, metres.

    This is the one place the rule is written. The margin is 1 mm unless the layout declares a
    smaller one (:attr:`maze.layout.Maze.margin`: a board whose route passes gaps barely wider
    than the ball says how much room they leave).
    """
    return float(ball_radius) + (DEFAULT_MARGIN if margin is None else float(margin))


def _fmt(v: float) -> str:
    """A number as plain text for messages (no numpy repr)."""
    return f"{float(v):.6g}"


# ---------------------------------------------------------------------------- rasters
@dataclass(frozen=True)
class Raster:
    """A pixel grid over the playing area, for pictures and image-based processing.

    Pixel ``(i, j)`` (row ``i`` from the top, column ``j`` from the left) covers world
    ``x in [x0 + j res, x0 + (j + 1) res)``, ``y in (y0 - (i + 1) res, y0 - i res]``.

    Attributes:
        res: pixel edge, metres.
        shape: ``(rows, cols)``.
        x0: world x of the raster's left edge, metres.
        y0: world y of the raster's top edge, metres.
    """

    res: float
    shape: tuple[int, int]
    x0: float
    y0: float

    @classmethod
    def over(cls, size: tuple[float, float], res: float) -> Raster:
        """The raster of pixel edge ``res`` centred on a playing area of ``size`` metres."""
        if not (math.isfinite(res) and res > 0):
            raise ValueError(f"raster resolution must be a positive number of metres, got {res}")
        w, h = size
        cols, rows = max(1, math.ceil(w / res - 1e-9)), max(1, math.ceil(h / res - 1e-9))
        return cls(float(res), (rows, cols), -cols * res / 2.0, rows * res / 2.0)

    def to_px(self, xy) -> np.ndarray:
        """World ``(..., 2)`` -> continuous ``(..., 2)`` (row, col); pixel centres at ``+0.5``."""
        xy = np.asarray(xy, dtype=float)
        return np.stack([(self.y0 - xy[..., 1]) / self.res, (xy[..., 0] - self.x0) / self.res],
                        axis=-1)

    def to_world(self, rc) -> np.ndarray:
        """Continuous ``(..., 2)`` (row, col) -> world ``(..., 2)`` metres."""
        rc = np.asarray(rc, dtype=float)
        return np.stack([self.x0 + rc[..., 1] * self.res, self.y0 - rc[..., 0] * self.res],
                        axis=-1)

    def pixel_of(self, xy) -> np.ndarray:
        """Integer pixel(s) ``(..., 2)`` holding world point(s); may lie off the raster."""
        return np.floor(self.to_px(xy)).astype(np.int64)

    def centre(self, ij) -> np.ndarray:
        """World centre(s) of integer pixel(s) ``(..., 2)``."""
        return self.to_world(np.asarray(ij, dtype=float) + 0.5)

    def centres(self) -> np.ndarray:
        """``(rows, cols, 2)`` world centres of every pixel."""
        rows, cols = self.shape
        x = self.x0 + (np.arange(cols) + 0.5) * self.res
        y = self.y0 - (np.arange(rows) + 0.5) * self.res
        xx, yy = np.meshgrid(x, y)
        return np.stack([xx, yy], axis=-1)

    def on_raster(self, ij) -> np.ndarray:
        """Whether integer pixel(s) ``(..., 2)`` lie on the raster."""
        ij = np.asarray(ij)
        return ((ij[..., 0] >= 0) & (ij[..., 0] < self.shape[0]) & (ij[..., 1] >= 0)
                & (ij[..., 1] < self.shape[1]))

    def window(self, lo, hi) -> tuple[int, int, int, int]:
        """Pixel index ranges ``(r0, r1, c0, c1)`` (half-open, clipped) whose centres may lie in
        the world box ``lo <= (x, y) <= hi``."""
        c0 = max(0, math.floor((lo[0] - self.x0) / self.res - 0.5))
        c1 = min(self.shape[1], math.ceil((hi[0] - self.x0) / self.res + 0.5))
        r0 = max(0, math.floor((self.y0 - hi[1]) / self.res - 0.5))
        r1 = min(self.shape[0], math.ceil((self.y0 - lo[1]) / self.res + 0.5))
        return r0, r1, c0, c1


# ---------------------------------------------------------------------------- grid -> boxes
def merge_cells(cells: np.ndarray) -> np.ndarray:
    """Cover the True cells of a grid with few disjoint rectangles (greedy maximal rectangles).

    Runs the greedy cover row-first and column-first and keeps the one with fewer rectangles.

    Args:
        cells: ``(H, W)`` bool grid.

    Returns:
        ``(K, 4)`` int rows ``(r0, c0, r1, c1)``, half-open cell ranges.
    """

    def cover(grid: np.ndarray) -> list[tuple[int, int, int, int]]:
        todo = grid.copy()
        rects = []
        for r, c in np.argwhere(grid):
            if not todo[r, c]:
                continue
            run = todo[r, c:]
            c1 = c + (int(np.argmin(run)) if not run.all() else len(run))
            r1 = r + 1
            while r1 < grid.shape[0] and todo[r1, c:c1].all():
                r1 += 1
            todo[r:r1, c:c1] = False
            rects.append((int(r), int(c), int(r1), int(c1)))
        return rects

    cells = np.asarray(cells, dtype=bool)
    rows_first = cover(cells)
    cols_first = [(c0, r0, c1, r1) for r0, c0, r1, c1 in cover(cells.T)]
    best = rows_first if len(rows_first) <= len(cols_first) else cols_first
    return np.array(best, dtype=int).reshape(-1, 4)


def _cells_to_metres(rects: np.ndarray, shape: tuple[int, int], cell: float) -> np.ndarray:
    h, w = shape
    r = rects.astype(float)
    x0 = (r[:, 1] - w / 2.0) * cell
    x1 = (r[:, 3] - w / 2.0) * cell
    y1 = (h / 2.0 - r[:, 0]) * cell
    y0 = (h / 2.0 - r[:, 2]) * cell
    return np.stack([x0, y0, x1, y1], axis=1).reshape(-1, 4)


# ---------------------------------------------------------------------------- distances
def box_distance(xy: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` to boxes ``(P, 4)`` (paired rows); 0 inside."""
    dx = np.maximum(np.maximum(boxes[:, 0] - xy[:, 0], xy[:, 0] - boxes[:, 2]), 0.0)
    dy = np.maximum(np.maximum(boxes[:, 1] - xy[:, 1], xy[:, 1] - boxes[:, 3]), 0.0)
    return np.hypot(dx, dy)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` to segments ``a -> b`` (``(P, 2)`` each, paired)."""
    ab = b - a
    l2 = (ab**2).sum(axis=1)
    t = np.where(l2 > 0, ((p - a) * ab).sum(axis=1) / np.where(l2 > 0, l2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * ab - p).T)


def _as_array(value, cols: int, what: str, loc) -> np.ndarray:
    if value is None:
        return np.zeros((0, cols))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        rows = list(value) if isinstance(value, Iterable) else [value]
        for i, row in enumerate(rows):
            try:
                r = np.asarray(row, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise LayoutError(f"{loc(what, i)} must be {cols} numbers, got {row!r}"
                                  ) from None
            if r.shape != (cols,):
                raise LayoutError(f"{loc(what, i)} must have {cols} numbers, got "
                                  f"{len(r)}: {row!r}") from None
        raise LayoutError(f"{loc(what)} must be a list of {cols}-number rows") from None
    if arr.size == 0:
        return np.zeros((0, cols))
    if arr.ndim == 1 and arr.shape[0] == cols:
        raise LayoutError(f"{loc(what)} must be a list of rows of {cols} numbers "
                          f"(got a single row {arr.tolist()}; wrap it in a list)")
    if arr.ndim != 2 or arr.shape[1] != cols:
        raise LayoutError(f"{loc(what)} must have shape (N, {cols}), got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        i, j = bad[0]
        raise LayoutError(f"{loc(what, i)} holds a non-finite number {arr[i, j]}")
    return arr


def _as_point(value, what: str, loc) -> np.ndarray | None:
    if value is None:
        return None
    try:
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise LayoutError(f"{loc(what)} must be an (x, y) pair of numbers, got {value!r}"
                          ) from None
    if p.shape != (2,) or not np.isfinite(p).all():
        raise LayoutError(f"{loc(what)} must be an (x, y) pair of finite numbers, got "
                          f"{value!r}")
    return p


def _nearest(tree, points: np.ndarray) -> np.ndarray:
    """Exact distance from each point ``(P, 2)`` to the nearest geometry of an STR-tree."""
    import shapely

    idx, dist = tree.query_nearest(shapely.points(points), return_distance=True,
                                   all_matches=False)
    out = np.full(len(points), np.inf)
    out[idx[0]] = dist
    return out


# ---------------------------------------------------------------------------- the board
class Geometry:
    """A board in metres: the playing area, wall rectangles, round and square holes, a course.

    Args:
        size: ``(width, height)`` of the playing area, metres. The area is enclosed by the
            board's frame: its edge is a wall.
        walls: ``(K, 4)`` axis-aligned wall rectangles ``(x_min, y_min, x_max, y_max)``.
        holes: ``(N, 3)`` round holes ``(x, y, radius)``; the ball falls in once its centre is
            over a disc.
        pits: ``(P, 4)`` square holes ``(x_min, y_min, x_max, y_max)``: the hole cells of a grid
            layout (merged), with the same rule.
        course: ``(M, 2)`` ordered waypoints of the route a person would draw, or None.
        source: what the geometry came from (a file name), for error messages.
        lines: optional ``{field: line}`` and ``{(field, index): line}`` of a source file, so
            that messages name the line of the offending item.

    Raises:
        LayoutError: naming ``source``, the field and the index of the offending item.

    Also reads like the dict of ARCHITECTURE.md: ``g["size"]``, ``g["walls"]``, ``g["holes"]``,
    ``g["pits"]``, ``g["course"]``.
    """

    FIELDS = ("size", "walls", "holes", "pits", "course")

    def __init__(self, size, walls=None, holes=None, pits=None, course=None,
                 source: str = "<geometry>", lines: dict | None = None) -> None:
        self.source = source
        self._lines = dict(lines or {})
        self._wall_tree = self._pit_tree = None
        try:
            sz = np.asarray(size, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise LayoutError(f"{self._loc('size')} must be (width, height) in metres, got {size!r}"
                              ) from None
        if sz.shape != (2,) or not np.isfinite(sz).all() or (sz <= 0).any():
            from maze.numbers import plain

            raise LayoutError(f"{self._loc('size')} must be two positive numbers of metres "
                              f"(width, height), got {plain(size)}")
        self.size = (float(sz[0]), float(sz[1]))
        hw, hh = self.size[0] / 2.0, self.size[1] / 2.0
        self.walls = _as_array(walls, 4, "walls", self._loc)
        self.pits = _as_array(pits, 4, "pits", self._loc)
        self.holes = _as_array(holes, 3, "holes", self._loc)
        for what, boxes in (("walls", self.walls), ("pits", self.pits)):
            for i, (x0, y0, x1, y1) in enumerate(boxes):
                if x1 <= x0:
                    raise LayoutError(f"{self._loc(what, i)}: x_max {_fmt(x1)} is not greater "
                                      f"than x_min {_fmt(x0)}")
                if y1 <= y0:
                    raise LayoutError(f"{self._loc(what, i)}: y_max {_fmt(y1)} is not greater "
                                      f"than y_min {_fmt(y0)}")
                if x0 < -hw - EPS or x1 > hw + EPS or y0 < -hh - EPS or y1 > hh + EPS:
                    raise LayoutError(
                        f"{self._loc(what, i)} ({_fmt(x0)}, {_fmt(y0)}, {_fmt(x1)}, {_fmt(y1)}) "
                        f"lies outside the playing area (x in +-{_fmt(hw)}, y in +-{_fmt(hh)} m)")
        for i, (x, y, r) in enumerate(self.holes):
            if not r > 0:
                raise LayoutError(
                    f"{self._loc('holes', i)}: radius must be positive, got {_fmt(r)}")
            if abs(x) > hw - r + EPS or abs(y) > hh - r + EPS:
                raise LayoutError(f"{self._loc('holes', i)} at ({_fmt(x)}, {_fmt(y)}) with radius "
                                  f"{_fmt(r)} does not lie inside the playing area")
        self.walls.setflags(write=False)
        self.pits.setflags(write=False)
        self.holes.setflags(write=False)
        if len(self.holes) and len(self.walls):
            d = self.wall_distance(self.holes[:, :2], edge=False)
            bad = np.flatnonzero(d < self.holes[:, 2] - EPS)
            if len(bad):
                i = int(bad[0])
                x, y, r = self.holes[i]
                raise LayoutError(f"{self._loc('holes', i)} at ({_fmt(x)}, {_fmt(y)}) with radius "
                                  f"{_fmt(r)} overlaps a wall ({_fmt(d[i] * 1000)} mm from its "
                                  f"centre)")
        if course is None:
            self.course = None
        else:
            c = _as_array(course, 2, "course", self._loc)
            if len(c) < 2:
                raise LayoutError(f"{self._loc('course')} needs at least 2 waypoints, got {len(c)}")
            out = np.flatnonzero((np.abs(c[:, 0]) > hw) | (np.abs(c[:, 1]) > hh))
            if len(out):
                i = int(out[0])
                raise LayoutError(f"{self._loc('course', i)} ({_fmt(c[i, 0])}, {_fmt(c[i, 1])}) "
                                  f"lies outside the playing area")
            c.setflags(write=False)
            self.course = c

    def _loc(self, field: str, index: int | None = None) -> str:
        """Where an item is: ``"<source>, line 12: walls[3]"``."""
        line = self._lines.get((field, index)) if index is not None else None
        line = line if line is not None else self._lines.get(field)
        where = self.source if line is None else f"{self.source}, line {line}"
        return f"{where}: {field}" + ("" if index is None else f"[{index}]")

    # ------------------------------------------------------------------ dict-like view
    def __getitem__(self, key: str):
        if key not in self.FIELDS:
            raise KeyError(f"{key!r}; a geometry has {', '.join(self.FIELDS)}")
        return getattr(self, key)

    def keys(self) -> tuple[str, ...]:
        return self.FIELDS

    def to_dict(self) -> dict:
        """Plain lists (JSON/YAML-ready), metres."""
        return {"size": list(self.size), "walls": self.walls.tolist(),
                "holes": self.holes.tolist(), "pits": self.pits.tolist(),
                "course": None if self.course is None else self.course.tolist()}

    def __repr__(self) -> str:
        w, h = self.size
        return (f"Geometry({w * 1000:g} x {h * 1000:g} mm, {len(self.walls)} walls, "
                f"{len(self.holes)} holes, {len(self.pits)} pits, "
                f"course={'none' if self.course is None else len(self.course)})")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_grid(cls, walls: np.ndarray, holes: np.ndarray, cell_size: float,
                  source: str = "<grid>") -> Geometry:
        """The geometry of a grid layout: merged wall rectangles and hole cells (as pits)."""
        walls = np.asarray(walls, dtype=bool)
        holes = np.asarray(holes, dtype=bool)
        h, w = walls.shape
        size = (w * cell_size, h * cell_size)
        wall_boxes = _cells_to_metres(merge_cells(walls), walls.shape, cell_size)
        pit_boxes = _cells_to_metres(merge_cells(holes & ~walls), walls.shape, cell_size)
        # Grid rectangles sit exactly on the area's edge; clip rounding so validation holds.
        hw, hh = size[0] / 2, size[1] / 2
        for b in (wall_boxes, pit_boxes):
            b[:, [0, 2]] = np.clip(b[:, [0, 2]], -hw, hw)
            b[:, [1, 3]] = np.clip(b[:, [1, 3]], -hh, hh)
        return cls(size, wall_boxes, None, pit_boxes, None, source=source)

    # ------------------------------------------------------------------ basics
    @property
    def half(self) -> tuple[float, float]:
        """Half width and half height of the playing area, metres."""
        return self.size[0] / 2.0, self.size[1] / 2.0

    def frame(self, thickness: float = FRAME_THICKNESS) -> np.ndarray:
        """``(4, 4)`` rectangles of the board's frame just outside the playing area."""
        hw, hh = self.half
        t = float(thickness)
        return np.array([[-hw - t, -hh - t, hw + t, -hh], [-hw - t, hh, hw + t, hh + t],
                         [-hw - t, -hh, -hw, hh], [hw, -hh, hw + t, hh]])

    def contains(self, xy) -> np.ndarray:
        """Whether world point(s) ``(..., 2)`` lie in the playing area (edge included)."""
        xy = np.asarray(xy, dtype=float)
        hw, hh = self.half
        return (np.abs(xy[..., 0]) <= hw + EPS) & (np.abs(xy[..., 1]) <= hh + EPS)

    def _trees(self):
        import shapely

        if self._wall_tree is None:
            w, p = self.walls, self.pits
            self._wall_tree = shapely.STRtree(shapely.box(w[:, 0], w[:, 1], w[:, 2], w[:, 3]))
            self._pit_tree = shapely.STRtree(shapely.box(p[:, 0], p[:, 1], p[:, 2], p[:, 3]))
        return self._wall_tree, self._pit_tree

    # ------------------------------------------------------------------ point queries
    def wall_distance(self, xy, edge: bool = True) -> np.ndarray:
        """Exact distance from point(s) ``(..., 2)`` to the nearest wall or (``edge``) the frame.

        Returns:
            ``(...)`` float metres; 0 inside a wall and outside the playing area.
        """

        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        out = np.full(len(flat), np.inf)
        if edge:
            hw, hh = self.half
            out = np.maximum(np.minimum(hw - np.abs(flat[:, 0]), hh - np.abs(flat[:, 1])), 0.0)
        if len(self.walls) and len(flat):
            out = np.minimum(out, _nearest(self._trees()[0], flat))
        return out.reshape(xy.shape[:-1])

    def hole_distance(self, xy) -> np.ndarray:
        """Exact distance from point(s) ``(..., 2)`` to the nearest hole's edge (disc or pit).

        Returns:
            ``(...)`` float metres; 0 over a hole; ``inf`` on a board without holes.
        """

        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        out = np.full(len(flat), np.inf)
        if len(self.holes) and len(flat):
            for start in range(0, len(flat), 4096):  # bound the (P, N) temporary
                part = flat[start:start + 4096]
                d = np.hypot(part[:, None, 0] - self.holes[None, :, 0],
                             part[:, None, 1] - self.holes[None, :, 1]) - self.holes[None, :, 2]
                out[start:start + 4096] = np.maximum(d.min(axis=1), 0.0)
        if len(self.pits) and len(flat):
            out = np.minimum(out, _nearest(self._trees()[1], flat))
        return out.reshape(xy.shape[:-1])

    def hole_at(self, xy) -> np.ndarray:
        """Which hole the ball centre at point(s) ``(..., 2)`` is over: the index of a disc in
        :attr:`holes`, ``len(holes) + k`` for pit ``k``, or -1 (not over a hole).

        The rule: a ball falls once its centre is strictly inside a hole's disc (or pit).
        """
        import shapely

        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        out = np.full(len(flat), -1, dtype=np.int64)
        if len(self.holes) and len(flat):
            for start in range(0, len(flat), 4096):  # bound the (P, N) temporary
                part = flat[start:start + 4096]
                d2 = ((part[:, None, 0] - self.holes[None, :, 0]) ** 2
                      + (part[:, None, 1] - self.holes[None, :, 1]) ** 2)
                inside = d2 < self.holes[None, :, 2] ** 2
                hit = np.flatnonzero(inside.any(axis=1))
                out[start + hit] = np.argmax(inside[hit], axis=1)
        if len(self.pits) and len(flat):
            _, tree = self._trees()
            pt, pit = tree.query(shapely.points(flat), predicate="within")  # strictly inside
            free = out[pt] < 0
            out[pt[free]] = len(self.holes) + pit[free]
        return out.reshape(xy.shape[:-1])

    def fits(self, xy, clearance: float, hole_clearance: float = 0.0) -> np.ndarray:
        """Whether a ball centre at point(s) ``(..., 2)`` keeps ``clearance`` from every wall and
        the frame and ``hole_clearance`` outside every hole (exact, within 1e-9 m)."""
        xy = np.asarray(xy, dtype=float)
        ok = self.contains(xy) & (self.wall_distance(xy) >= clearance - EPS)
        ok &= self.hole_at(xy) < 0
        if hole_clearance > 0:
            ok &= self.hole_distance(xy) >= hole_clearance - EPS
        return ok

    # ------------------------------------------------------------------ segment queries
    def segment_clear(self, a, b, clearance: float, hole_clearance: float = 0.0) -> np.ndarray:
        """Whether a ball centre can travel straight from ``a`` to ``b`` keeping ``clearance``
        from walls and the frame and ``hole_clearance`` outside every hole.

        Exact for the geometry (within 1e-9 m): the true segment-rectangle and segment-disc
        distances, not samples along the segment.

        Args:
            a: ``(2,)`` or ``(N, 2)`` start points, metres.
            b: ``(2,)`` or ``(N, 2)`` end points (broadcast against ``a``).
            clearance: metres from walls and the frame (>= 0).
            hole_clearance: metres outside the holes' edges (>= 0).

        Returns:
            bool for one segment, else ``(N,)`` bool.
        """
        import shapely

        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        scalar = a.ndim == 1 and b.ndim == 1
        a, b = np.broadcast_arrays(a.reshape(-1, 2), b.reshape(-1, 2))
        n = len(a)
        if n == 0:
            return np.zeros(0, dtype=bool)
        hw, hh = self.half
        c, hc = float(clearance), float(hole_clearance)
        # The area shrunk by the clearance is convex: both ends inside keeps the whole segment.
        lim = np.array([hw - c + EPS, hh - c + EPS])
        ok = (np.abs(a) <= lim).all(axis=1) & (np.abs(b) <= lim).all(axis=1)
        idx = np.flatnonzero(ok)
        if len(idx) and (len(self.walls) or len(self.pits)):
            lines = shapely.linestrings(np.stack([a[idx], b[idx]], axis=1))
            tree, pit_tree = self._trees()
            for t, dist in ((tree, c), (pit_tree, hc)):
                if len(t.geometries) == 0:
                    continue
                if dist > EPS:
                    hit = t.query(lines, predicate="dwithin", distance=dist - EPS)[0]
                else:
                    hit = t.query(lines, predicate="intersects")[0]
                ok[idx[np.unique(hit)]] = False
        idx = np.flatnonzero(ok)
        if len(idx) and len(self.holes):
            keep = self.holes[:, 2] + hc - EPS  # centre-to-segment distance needed, per hole
            lo = np.minimum(a[idx], b[idx]) - keep.max()
            hi = np.maximum(a[idx], b[idx]) + keep.max()
            hx, hy = self.holes[:, 0], self.holes[:, 1]
            for start in range(0, len(idx), 2048):
                sl = slice(start, start + 2048)
                near = ((hx[None] >= lo[sl, 0, None]) & (hx[None] <= hi[sl, 0, None])
                        & (hy[None] >= lo[sl, 1, None]) & (hy[None] <= hi[sl, 1, None]))
                si, hi_ = np.nonzero(near)
                if not len(si):
                    continue
                seg = idx[sl][si]
                d = point_segment_distance(self.holes[hi_, :2], a[seg], b[seg])
                ok[np.unique(seg[d < keep[hi_]])] = False
        return bool(ok[0]) if scalar else ok

    # ------------------------------------------------------------------ rasters
    def fit_raster(self, raster: Raster, clearance: float, hole_clearance: float = 0.0
                   ) -> np.ndarray:
        """``raster.shape`` bool: pixels whose centre :meth:`fits` (exact at each centre).

        Each obstacle marks only the pixels near it (its rectangle or disc grown by the
        clearance), so the cost grows with the obstacles' area, not with their count times the
        raster size.
        """
        rows, cols = raster.shape
        hw, hh = self.half
        x = raster.x0 + (np.arange(cols) + 0.5) * raster.res
        y = raster.y0 - (np.arange(rows) + 0.5) * raster.res
        ok = (np.abs(y)[:, None] <= hh - clearance + EPS) & (np.abs(x)[None, :] <= hw - clearance
                                                             + EPS)
        grow = [(self.walls, clearance, False), (self.pits, hole_clearance, True)]
        for boxes, c, strict in grow:
            for x0, y0, x1, y1 in boxes:
                r0, r1, c0, c1 = raster.window((x0 - c, y0 - c), (x1 + c, y1 + c))
                if r0 >= r1 or c0 >= c1:
                    continue
                dx = np.maximum(np.maximum(x0 - x[c0:c1], x[c0:c1] - x1), 0.0)
                dy = np.maximum(np.maximum(y0 - y[r0:r1], y[r0:r1] - y1), 0.0)
                d = np.hypot(dy[:, None], dx[None, :])
                blocked = d < c - EPS
                if strict:  # a pit blocks its own interior even with no clearance
                    blocked |= (dx[None, :] == 0) & (dy[:, None] == 0) & (
                        (x[None, c0:c1] > x0) & (x[None, c0:c1] < x1)
                        & (y[r0:r1, None] > y0) & (y[r0:r1, None] < y1))
                ok[r0:r1, c0:c1] &= ~blocked
        for hx, hy, hr in self.holes:
            reach = hr + hole_clearance
            r0, r1, c0, c1 = raster.window((hx - reach, hy - reach), (hx + reach, hy + reach))
            if r0 >= r1 or c0 >= c1:
                continue
            d = np.hypot(y[r0:r1, None] - hy, x[None, c0:c1] - hx)
            blocked = (d < hr) | (d < reach - EPS)
            ok[r0:r1, c0:c1] &= ~blocked
        return ok

    def masks(self, raster: Raster) -> tuple[np.ndarray, np.ndarray]:
        """``raster.shape`` bools: pixels whose centre lies in a wall (edge included), and
        pixels whose centre lies over a hole (strictly inside a disc or pit)."""
        rows, cols = raster.shape
        x = raster.x0 + (np.arange(cols) + 0.5) * raster.res
        y = raster.y0 - (np.arange(rows) + 0.5) * raster.res
        walls = np.zeros(raster.shape, dtype=bool)
        holes = np.zeros(raster.shape, dtype=bool)
        for mask, boxes, strict in ((walls, self.walls, False), (holes, self.pits, True)):
            for x0, y0, x1, y1 in boxes:
                r0, r1, c0, c1 = raster.window((x0, y0), (x1, y1))
                if r0 >= r1 or c0 >= c1:
                    continue
                xs, ys = x[c0:c1], y[r0:r1]
                if strict:
                    inside = ((ys > y0) & (ys < y1))[:, None] & ((xs > x0) & (xs < x1))[None]
                else:
                    inside = ((ys >= y0) & (ys <= y1))[:, None] & ((xs >= x0) & (xs <= x1))[None]
                mask[r0:r1, c0:c1] |= inside
        for hx, hy, hr in self.holes:
            r0, r1, c0, c1 = raster.window((hx - hr, hy - hr), (hx + hr, hy + hr))
            if r0 >= r1 or c0 >= c1:
                continue
            d2 = (y[r0:r1, None] - hy) ** 2 + (x[None, c0:c1] - hx) ** 2
            holes[r0:r1, c0:c1] |= d2 < hr * hr
        return walls, holes

    def components(self, raster: Raster, clearance: float, hole_clearance: float = 0.0
                   ) -> tuple[np.ndarray, int]:
        """Connected free regions of the ball centre on ``raster``.

        A pixel is free when its centre keeps ``clearance + res / 2`` from walls (and the
        hole clearance): then the straight step between two 4-neighbouring free centres keeps
        at least ``clearance`` (each point of it is within ``res / 2`` of an end), so pixels of
        one label are joined by a route that keeps the clearances. Passages narrower than about
        a pixel may split a region; use a finer raster for them.

        Returns:
            ``(labels, n)``: ``raster.shape`` int32 labels (0 = not free) and the region count.
        """
        import cv2

        free = self.fit_raster(raster, clearance + raster.res / 2.0,
                               hole_clearance + raster.res / 2.0)
        n, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=4)
        return labels.astype(np.int32), int(n) - 1

    # ------------------------------------------------------------------ free regions
    def free_region(self, clearance: float, hole_clearance: float = 0.0):
        """Where a ball centre keeping the clearances may be, as shapely polygons.

        The obstacles are grown by the clearances with polygonal arcs of 16 segments per quarter
        circle, whose chords lie inside the true arcs: the region is larger than the exact one
        by at most ``clearance * (1 - cos(pi / 64))`` (0.009 mm at 7.35 mm). Use it to tell the
        connected regions apart and to draw points from them; judge a point or a segment with
        :meth:`fits` and :meth:`segment_clear`.

        Returns:
            A shapely ``Polygon`` or ``MultiPolygon`` (possibly empty), cached per clearances.
        """
        import shapely

        key = (round(float(clearance), 12), round(float(hole_clearance), 12))
        cache = self.__dict__.setdefault("_regions", {})
        if key not in cache:
            hw, hh = self.half
            c, hc = key
            if c >= min(hw, hh):
                cache[key] = shapely.Polygon()
                return cache[key]
            region = shapely.box(-hw + c, -hh + c, hw - c, hh - c)
            parts = []
            if len(self.walls):
                parts.append(shapely.buffer(shapely.box(*self.walls.T), c, quad_segs=16)
                             if c > 0 else shapely.box(*self.walls.T))
            if len(self.pits):
                parts.append(shapely.buffer(shapely.box(*self.pits.T), hc, quad_segs=16)
                             if hc > 0 else shapely.box(*self.pits.T))
            if len(self.holes):
                parts.append(shapely.buffer(shapely.points(self.holes[:, :2]),
                                            self.holes[:, 2] + hc, quad_segs=16))
            if parts:
                region = region.difference(shapely.union_all(np.concatenate(parts)))
            cache[key] = region
        return cache[key]

    def regions(self, clearance: float, hole_clearance: float = 0.0) -> list:
        """The connected parts of :meth:`free_region`, largest first (shapely polygons)."""
        region = self.free_region(clearance, hole_clearance)
        parts = [g for g in getattr(region, "geoms", [region]) if not g.is_empty]
        return sorted(parts, key=lambda g: -g.area)

    # ------------------------------------------------------------------ sampling
    def sample_in(self, rng: np.random.Generator, polygon, clearance: float,
                  hole_clearance: float = 0.0, n: int = 1, max_draws: int = 200_000
                  ) -> np.ndarray:
        """``(n, 2)`` points drawn uniformly in ``polygon`` (a part of :meth:`regions`) where the
        ball fits exactly.

        Raises:
            LayoutError: fewer than ``n`` found in ``max_draws`` draws.
        """
        import shapely

        x0, y0, x1, y1 = polygon.bounds
        found: list[np.ndarray] = []
        count = drawn = 0
        while count < n:
            if drawn >= max_draws:
                raise LayoutError(f"{self.source}: found only {count} of {n} points in a free "
                                  f"region in {drawn} draws")
            batch = 64 + 4 * (n - count)
            pts = rng.uniform((x0, y0), (x1, y1), size=(batch, 2))
            drawn += batch
            ok = shapely.contains_xy(polygon, pts[:, 0], pts[:, 1])
            ok[ok] = self.fits(pts[ok], clearance, hole_clearance)
            found.append(pts[ok])
            count += int(ok.sum())
        return np.vstack(found)[:n]

    def sample_fits(self, rng: np.random.Generator, n: int, clearance: float,
                    hole_clearance: float = 0.0, max_draws: int = 2_000_000) -> np.ndarray:
        """``(n, 2)`` points drawn uniformly over the places where the ball fits.

        Raises:
            LayoutError: fewer than ``n`` found in ``max_draws`` uniform draws (no room).
        """
        hw, hh = self.half
        found: list[np.ndarray] = []
        count = drawn = 0
        while count < n:
            if drawn >= max_draws:
                raise LayoutError(
                    f"{self.source}: no room for a ball centre keeping {_fmt(clearance * 1000)} mm "
                    f"from walls and {_fmt(hole_clearance * 1000)} mm from holes "
                    f"({count} of {n} points in {drawn} draws)")
            batch = max(256, 4 * (n - count))
            pts = rng.uniform((-hw, -hh), (hw, hh), size=(batch, 2))
            drawn += batch
            pts = pts[self.fits(pts, clearance, hole_clearance)]
            found.append(pts)
            count += len(pts)
        return np.vstack(found)[:n]

    def nearest_fit(self, xy, clearance: float, hole_clearance: float = 0.0,
                    res: float | None = None) -> np.ndarray | None:
        """The point nearest to ``xy`` where the ball fits (itself if it does), or None.

        Searches pixel centres of a raster of edge ``res`` (default a fifth of the clearance,
        at most 1 mm) in growing squares around ``xy``; the answer is checked exactly.
        """
        p = np.asarray(xy, dtype=float).reshape(2)
        if bool(self.fits(p, clearance, hole_clearance)):
            return p.copy()
        res = float(res) if res is not None else min(max(clearance, 1e-4) / 5.0, 1e-3)
        span = res * 8
        limit = max(self.size) * 1.5
        while span <= limit:
            k = int(math.ceil(span / res))
            offs = (np.arange(-k, k + 1) + 0.0) * res
            grid = np.stack(np.meshgrid(offs, offs), axis=-1).reshape(-1, 2) + p
            grid = grid[self.contains(grid)]
            ok = self.fits(grid, clearance, hole_clearance)
            if ok.any():
                cand = grid[ok]
                return cand[np.argmin(((cand - p) ** 2).sum(axis=1))].copy()
            span *= 2
        return None

    def route_length_bound(self, clearance: float) -> float:
        """An estimate of the longest route a ball centre may need, metres (the geodesic
        diameter of the free region, measured on a coarse raster with 4-neighbour steps).

        Used to size default episode limits to the layout, never as a correctness bound.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        area = self.size[0] * self.size[1]
        res = max(clearance / 2.0, math.sqrt(area / 150_000.0))
        raster = Raster.over(self.size, res)
        free = self.fit_raster(raster, clearance / 2.0, 0.0)
        ids = -np.ones(free.shape, dtype=np.int64)
        ids[free] = np.arange(int(free.sum()))
        if free.sum() < 2:
            return float(max(self.size))
        pairs = []
        for da, db in ((ids[:, :-1], ids[:, 1:]), (ids[:-1, :], ids[1:, :])):
            m = (da >= 0) & (db >= 0)
            pairs.append(np.stack([da[m], db[m]], axis=1))
        e = np.vstack(pairs)
        n = int(free.sum())
        adj = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
        best = 0.0
        src = 0
        for _ in range(2):  # double sweep: farthest from any, then farthest from that
            d = dijkstra(adj, directed=False, indices=src, unweighted=True)
            d[~np.isfinite(d)] = -1
            src = int(np.argmax(d))
            best = max(best, float(d[src]))
        return best * res
