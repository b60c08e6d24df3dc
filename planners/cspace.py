"""Configuration space of the ball: where its centre may be, judged exactly on the board.

Every planner works on one :class:`CSpace`. Two clearances define it (README, "Clearances"):
``clearance`` is what the ball centre keeps from walls and the board's frame (the steel ball's
radius + 1 mm by default), ``hole_clearance`` what it keeps *outside* every hole's edge (1 mm by
default): a ball touches a wall once its centre comes within its radius, but falls into a hole
only once its centre is over it.

Two layers, one truth:

- **The exact engine** (:class:`maze.geometry.Geometry`): rectangles and discs, exact distances,
  and the one line-of-sight test of the project (:meth:`CSpace.line_of_sight` calls
  ``Geometry.segment_clear``; the env and the plan follower ask the same engine). Every returned
  path is checked with it.
- **A working raster** for the image-based planners (regions, blur, labels, fovea, quadtree). Its
  pixel edge ``res`` follows from the clearances and the layout, not from grid cells
  (:func:`resolution`): fine enough that every open neck of the C-space (the narrowest place
  between two obstacles, found exactly from the geometry) keeps a 4-connected chain of free
  pixels, never coarser than a third of the curvature radius of the C-space's rounded
  boundaries. A pixel is free when its centre keeps the clearances, judged exactly, plus a
  small margin near the rounded parts of the C-space's boundary (:func:`fit_pixels`,
  :func:`curvature_margin`: about ``res^2 / clearance``, 0.015 mm at 6.35 mm and 0.3 mm pixels):
  then every point of a 2 x 2 block of free pixels, and every segment between 8-neighbouring
  free pixels, keeps the clearances exactly, so a raster path is an exact path.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from maze.geometry import EPS, Raster, default_clearance
from maze.layout import Maze
from maze.numbers import plain

logger = logging.getLogger(__name__)

DEFAULT_CLEARANCE = default_clearance()  # metres: kept for older imports (7.35 mm)
MAX_PIXELS = 30_000_000  # working raster budget (bool and int32 arrays: about 0.2 GB)
MIN_NECK = 0.0002  # m: necks narrower than this (0.1 mm a side) are not refined for
NECK_FACTOR = 1.5  # a neck keeps at least this many pixels across (a band at any angle)
CURVE_SHARE = 1.0 / 3.0  # res <= this share of the smallest curvature radius of the C-space
MIN_SIDE_PX = 48  # the raster has at least this many pixels across the board's short side


def check_clearances(clearance, hole_clearance) -> tuple[float, float]:
    """Validate the two clearances (metres).

    Raises:
        ValueError: naming the value when it is not a finite non-negative number.
    """
    out = []
    for what, v in (("clearance", clearance), ("hole_clearance", hole_clearance)):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{what}={plain(v)}: must be a number of metres") from None
        if not math.isfinite(f) or f < 0:
            raise ValueError(f"{what}={plain(v)}: must be a finite non-negative number of metres "
                             f"(it would leave the ball no defined free space)")
        out.append(f)
    return out[0], out[1]


def curvature_margin(res: float, radius: float) -> float:
    """Extra clearance a pixel centre keeps so that its neighbourhood keeps the true one, metres.

    A point ``x`` inside a square of side ``res`` whose four corners are at least ``R + margin``
    from the centre ``y`` of a disc of radius ``R`` (a C-space obstacle's rounded boundary is
    such a disc: a wall grown by ``clearance``, a hole grown by ``hole_clearance``; a flat side
    is the limit ``R -> inf``) lies outside the disc: one corner ``z`` has
    ``(z - x) . (x - y) <= 0``, so ``|z - y|^2 <= |x - y|^2 + 2 res^2``. Hence
    ``margin = sqrt(R^2 + 2 res^2) - R`` (about ``res^2 / R``; ``sqrt(2) res`` for ``R = 0``).

    Args:
        res: pixel edge, metres.
        radius: the smallest curvature radius of the obstacles' grown boundaries, metres.
    """
    return math.sqrt(radius * radius + 2.0 * res * res) - radius


def _obstacles(geometry, clearance: float, hole_clearance: float):
    """Shapely geometries of every obstacle (walls, frame, pits, disc centres) and how far the
    ball centre keeps from each, metres."""
    import shapely

    g = geometry
    frame = g.frame(max(g.size))
    parts = [(g.walls, clearance), (frame, clearance), (g.pits, hole_clearance)]
    geoms, grow, kind = [], [], []
    for k, (boxes, c) in enumerate(parts):
        if len(boxes):
            geoms.append(shapely.box(*np.asarray(boxes).T))
            grow.append(np.full(len(boxes), c))
            kind.append(np.full(len(boxes), k))
    if len(g.holes):
        geoms.append(shapely.points(g.holes[:, :2]))
        grow.append(g.holes[:, 2] + hole_clearance)
        kind.append(np.full(len(g.holes), 3))
    return np.concatenate(geoms), np.concatenate(grow), np.concatenate(kind)


def necks(geometry, clearance: float, hole_clearance: float, widest: float) -> dict:
    """The open necks of the C-space: pairs of obstacles whose clearance zones leave a gap of at
    most ``widest`` metres between them, where the gap's middle keeps both clearances exactly.

    Returns:
        dict of arrays: ``width`` ``(P,)`` metres (the gap the ball centre has there), ``point``
        ``(P, 2)`` the middle of the gap, ``pair`` ``(P, 2)`` obstacle indices (walls, frame
        sides, pits, then holes), ``axis`` ``(P, 2)`` the unit direction along the passage.
    """
    import shapely

    geoms, grow, _ = _obstacles(geometry, clearance, hole_clearance)
    empty = {"width": np.zeros(0), "point": np.zeros((0, 2)), "pair": np.zeros((0, 2), int),
             "axis": np.zeros((0, 2))}
    if len(geoms) < 2:
        return empty
    tree = shapely.STRtree(geoms)
    reach = grow + grow.max() + widest
    i, j = tree.query(geoms, predicate="dwithin", distance=reach)
    keep = i < j
    i, j = i[keep], j[keep]
    if not len(i):
        return empty
    d = shapely.distance(geoms[i], geoms[j])
    gap = d - grow[i] - grow[j]
    sel = (gap > 0) & (gap <= widest)
    i, j, d, gap = i[sel], j[sel], d[sel], gap[sel]
    if not len(i):
        return empty
    line = shapely.get_coordinates(shapely.shortest_line(geoms[i], geoms[j])).reshape(-1, 2, 2)
    u = (line[:, 1] - line[:, 0]) / d[:, None]
    mid = line[:, 0] + u * (grow[i] + gap / 2.0)[:, None]
    ok = geometry.fits(mid, clearance, hole_clearance)
    return {"width": gap[ok], "point": mid[ok], "pair": np.stack([i[ok], j[ok]], axis=1),
            "axis": np.stack([-u[ok, 1], u[ok, 0]], axis=1)}


def _curve_radius(geometry, clearance: float, hole_clearance: float) -> float:
    """The smallest curvature radius of the C-space's rounded boundaries (walls' grown corners,
    grown discs), metres; square holes' corners are left out (their margins stay local)."""
    r = [clearance] if len(geometry.walls) else []
    if len(geometry.holes):
        r.append(float(geometry.holes[:, 2].min()) + hole_clearance)
    return min(r) if r else math.inf


def margins(res: float, geometry, clearance: float, hole_clearance: float
            ) -> tuple[float, float]:
    """``(wall_margin, hole_margin)``: the largest :func:`curvature_margin` of the walls' corners
    and of the holes (discs and the corners of square holes), metres."""
    mw = curvature_margin(res, clearance) if len(geometry.walls) else 0.0
    mh = 0.0
    if len(geometry.holes):
        mh = curvature_margin(res, float(geometry.holes[:, 2].min()) + hole_clearance)
    if len(geometry.pits):
        mh = max(mh, curvature_margin(res, hole_clearance))
    return mw, mh


def fit_pixels(geometry, raster: Raster, clearance: float, hole_clearance: float
               ) -> np.ndarray:
    """``raster.shape`` bool: pixels free on the working surface.

    A pixel is free when its centre keeps the clearances exactly and, near a rounded part of
    the C-space's boundary (a wall's or square hole's grown corner, within ``sqrt(2) res`` of
    the corner's quadrant; a grown disc), :func:`curvature_margin` more. Flat sides and the
    frame need no margin (the half-plane argument of :func:`curvature_margin` with
    ``R -> inf``). Then every point of a 2 x 2 block of free pixels, and every segment between
    8-neighbouring free pixels, keeps the clearances exactly.
    """
    from planners._kernels import block_boxes, block_discs

    g = geometry
    res = raster.res
    rows, cols = raster.shape
    hw, hh = g.half
    x = raster.x0 + (np.arange(cols) + 0.5) * res
    y = raster.y0 - (np.arange(rows) + 0.5) * res
    ok = (np.abs(y)[:, None] <= hh - clearance + EPS) & (np.abs(x)[None, :] <= hw - clearance
                                                         + EPS)
    side = math.sqrt(2.0) * res
    for boxes, c, pit in ((g.walls, clearance, False), (g.pits, hole_clearance, True)):
        if len(boxes):  # compiled: one loop per box over the pixels near it
            reach = c + curvature_margin(res, c)
            block_boxes(ok, x, y, raster.x0, raster.y0, res,
                        np.ascontiguousarray(boxes, dtype=np.float64), float(c), float(reach),
                        side, pit, EPS)
    if len(g.holes):
        big = g.holes[:, 2] + hole_clearance
        margin = np.sqrt(big * big + 2.0 * res * res) - big  # curvature_margin per disc
        block_discs(ok, x, y, raster.x0, raster.y0, res,
                    np.ascontiguousarray(g.holes, dtype=np.float64), float(hole_clearance),
                    margin)
    return ok


def resolution(geometry, clearance: float, hole_clearance: float,
               max_pixels: int = MAX_PIXELS) -> tuple[float, dict]:
    """The working raster's pixel edge for a layout and its clearances, metres.

    The coarsest edge such that (1) it is at most :data:`CURVE_SHARE` of the smallest curvature
    radius of the C-space (at least 1 mm) and the board's short side over :data:`MIN_SIDE_PX`,
    and (2) every open neck of width ``w`` (:func:`necks`, ``w >= MIN_NECK``) keeps
    ``w - 2 margin >= NECK_FACTOR res``. A raster over ``max_pixels`` is coarsened to the
    budget (a warning names the necks it may close).

    Returns:
        ``(res, info)``; ``info`` holds ``narrowest_neck`` (m, or None) and ``necks`` (count).
    """
    w, h = geometry.size
    curve = _curve_radius(geometry, clearance, hole_clearance)
    cap = min(max(curve, 0.001) * CURVE_SHARE, min(w, h) / MIN_SIDE_PX)

    def margin(res: float) -> float:
        return max(margins(res, geometry, clearance, hole_clearance))

    widest = NECK_FACTOR * cap + 2.0 * margin(cap)
    found = necks(geometry, clearance, hole_clearance, widest)
    width = found["width"][found["width"] >= MIN_NECK]
    res = cap
    narrow = float(width.min()) if len(width) else None
    sel = found["width"] >= MIN_NECK
    if narrow is not None:
        lo, hi = 0.0, cap  # the largest res with narrow - 2 margin(res) >= NECK_FACTOR res
        for _ in range(50):
            mid = (lo + hi) / 2.0
            lo, hi = (mid, hi) if narrow - 2.0 * margin(mid) >= NECK_FACTOR * mid else (lo, mid)
        res = min(res, max(lo, 1e-6))
    floor = math.sqrt(w * h / float(max_pixels))
    if res < floor:
        logger.warning(
            "a %.3f mm neck needs %.4f mm pixels, over the %d-pixel budget: using %.4f mm, "
            "necks narrower than about %.3f mm may close", narrow * 1e3, res * 1e3, max_pixels,
            floor * 1e3, (NECK_FACTOR * floor + 2 * margin(floor)) * 1e3)
        res = floor
    return res, {"narrowest_neck": narrow, "necks": int(len(width)),
                 "neck_points": found["point"][sel], "neck_axes": found["axis"][sel]}


class CSpace:
    """The free space of the ball centre: exact queries and a working raster.

    Args:
        maze: the layout (grid or metric board).
        clearance: metres the ball centre keeps from walls and the frame; None for the steel
            ball's radius + 1 mm (:func:`maze.geometry.default_clearance`).
        hole_clearance: metres the ball centre keeps outside every hole's edge; None for 1 mm.
        res: pixel edge of the working raster, metres; None derives it (:func:`resolution`).
        max_pixels: budget of the working raster.

    Raises:
        ValueError: a clearance negative or NaN, or leaving no free space (naming the value and
            what it leaves).

    Attributes:
        maze, geometry: the layout and its exact geometry.
        clearance, hole_clearance: metres.
        res: pixel edge, metres (``px`` is the same).
        raster: the :class:`maze.geometry.Raster` of the working surface.
        shape: ``(Hp, Wp)``.
        margin: ``(wall, hole)`` extra clearance of the free pixels, metres.
        free_px: ``(Hp, Wp)`` bool, pixels whose centre keeps the clearances plus the margins.
        labels: ``(Hp, Wp)`` int32 4-connected component of each free pixel (0 = not free).
        n_components: number of free components.
        info: how ``res`` was chosen (``narrowest_neck``, ``necks``).
    """

    def __init__(self, maze: Maze, clearance: float | None = None,
                 hole_clearance: float | None = None, res: float | None = None,
                 max_pixels: int = MAX_PIXELS) -> None:
        import cv2

        if clearance is None:
            clearance = default_clearance(margin=maze.margin)
        if hole_clearance is None:
            hole_clearance = maze.hole_margin
        self.clearance, self.hole_clearance = check_clearances(clearance, hole_clearance)
        self.maze = maze
        self.geometry = g = maze.geometry
        c, hc = self.clearance, self.hole_clearance
        if res is None:
            res, self.info = resolution(g, c, hc, max_pixels)
        else:
            if not (math.isfinite(float(res)) and float(res) > 0):
                raise ValueError(f"res must be a positive number of metres, got {res!r}")
            pixels = math.ceil(g.size[0] / float(res)) * math.ceil(g.size[1] / float(res))
            if pixels > max_pixels:
                raise ValueError(f"res={float(res):g} m makes a raster of {pixels} pixels on "
                                 f"layout {maze.name!r}, over the budget of {max_pixels}")
            self.info = {"narrowest_neck": None, "necks": 0, "neck_points": np.zeros((0, 2)),
                         "neck_axes": np.zeros((0, 2))}
        self.res = float(res)
        self.raster = Raster.over(g.size, self.res)
        self.shape = self.raster.shape
        self.margin = margins(self.res, g, c, hc)
        self.free_px = fit_pixels(g, self.raster, c, hc)
        n, labels = cv2.connectedComponents(self.free_px.astype(np.uint8), connectivity=4)
        self.labels = labels.astype(np.int32)
        self.n_components = int(n) - 1
        if self.n_components == 0:
            self._no_room()
        self._nearest: np.ndarray | None = None

    def _no_room(self) -> None:
        g, c, hc = self.geometry, self.clearance, self.hole_clearance
        where = f"layout {self.maze.name!r}"
        hw, hh = g.half
        if c >= min(hw, hh):
            raise ValueError(f"clearance={c!r} m leaves no free space on {where}: the board is "
                             f"{2 * hw * 1000:g} x {2 * hh * 1000:g} mm")
        region = g.free_region(c, hc)
        if region.is_empty:
            wall_only = g.free_region(c, 0.0)
            what = (f"hole_clearance={hc!r} m closes what the walls leave" if not
                    wall_only.is_empty else f"clearance={c!r} m from walls leaves no room")
            raise ValueError(f"clearance={c!r} m and hole_clearance={hc!r} m leave no free space "
                             f"on {where} ({what})")
        raise ValueError(
            f"clearance={c!r} m and hole_clearance={hc!r} m leave only slivers on {where} "
            f"({region.area * 1e6:.3g} mm^2, narrower than the {self.res * 1000:.3g} mm raster)")

    # ------------------------------------------------------------------ old names
    @property
    def px(self) -> float:
        """Pixel edge of the working raster, metres (same as :attr:`res`)."""
        return self.res

    @property
    def px_per_cell(self) -> float:
        """Pixels per grid cell (for pictures of grid layouts; planners use metres)."""
        return self.maze.cell_size / self.res

    # ------------------------------------------------------------------ transforms
    def to_px(self, xy) -> np.ndarray:
        """World ``(..., 2)`` metres -> continuous raster ``(..., 2)`` (row, col) in pixels.

        Pixel ``(i, j)`` covers ``[i, i + 1) x [j, j + 1)``; its centre is ``(i + 0.5, j + 0.5)``.
        """
        return self.raster.to_px(xy)

    def to_world(self, rc) -> np.ndarray:
        """Continuous raster ``(..., 2)`` (row, col) -> world ``(..., 2)`` metres."""
        return self.raster.to_world(rc)

    def px_centre(self, ij) -> np.ndarray:
        """World centre(s) of integer pixel(s) ``(..., 2)`` (row, col)."""
        return self.raster.centre(ij)

    def pixel_of(self, xy) -> np.ndarray:
        """Integer pixel(s) ``(..., 2)`` containing world point(s); may lie off the raster."""
        return self.raster.pixel_of(xy)

    def on_raster(self, ij) -> np.ndarray:
        """Whether integer pixel(s) ``(..., 2)`` lie on the raster."""
        return self.raster.on_raster(ij)

    def metres_to_px(self, metres: float) -> float:
        """A length in pixels of the working raster."""
        return float(metres) / self.res

    # ------------------------------------------------------------------ exact queries
    def is_free(self, xy) -> np.ndarray | bool:
        """Whether a ball centre at world point(s) ``(..., 2)`` keeps both clearances (exact)."""
        xy = np.asarray(xy, dtype=float)
        ok = self.geometry.fits(xy, self.clearance, self.hole_clearance)
        return bool(ok) if xy.ndim == 1 else ok

    def line_of_sight(self, a, b) -> np.ndarray | bool:
        """Whether the ball centre can travel straight from ``a`` to ``b`` keeping both
        clearances: the project's one exact engine (``Geometry.segment_clear``).

        Args:
            a: ``(2,)`` or ``(N, 2)`` world start points, metres.
            b: ``(2,)`` or ``(N, 2)`` world end points (broadcast against ``a``).

        Returns:
            bool, or ``(N,)`` bool array.
        """
        return self.geometry.segment_clear(a, b, self.clearance, self.hole_clearance)

    def clearances_of(self, a, b) -> tuple[np.ndarray, np.ndarray]:
        """Exact smallest distances of segments ``a -> b`` ``(N, 2)`` to walls or the frame and
        to the holes' edges, metres (``inf`` where there are none): what a path keeps."""
        import shapely

        from maze.geometry import point_segment_distance

        g = self.geometry
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        a, b = np.broadcast_arrays(a, b)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        hw, hh = g.half
        edge = np.minimum(np.minimum(hw - np.abs(a[:, 0]), hw - np.abs(b[:, 0])),
                          np.minimum(hh - np.abs(a[:, 1]), hh - np.abs(b[:, 1])))
        wall = edge.copy()
        hole = np.full(len(a), np.inf)
        for boxes, out in ((g.walls, wall), (g.pits, hole)):
            if len(boxes):
                tree = shapely.STRtree(shapely.box(*np.asarray(boxes).T))
                idx, dist = tree.query_nearest(lines, return_distance=True, all_matches=False)
                near = np.full(len(a), np.inf)
                np.minimum.at(near, idx[0], dist)
                np.minimum(out, near, out=out)
        for x, y, r in g.holes:
            p = np.broadcast_to([x, y], a.shape)
            np.minimum(hole, point_segment_distance(p, a, b) - r, out=hole)
        return wall, hole

    # ------------------------------------------------------------------ raster queries
    def component(self, xy) -> np.ndarray:
        """Free component label of world point(s) ``(..., 2)``; 0 when none is in reach.

        A point on a free pixel has that pixel's label; a point that keeps the clearances but
        lies between free pixels takes the label of the nearest free pixel within a few pixels
        whose centre it sees (exact line of sight).
        """
        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        ij = self.pixel_of(flat)
        ok = self.on_raster(ij)
        out = np.zeros(len(flat), dtype=np.int32)
        out[ok] = self.labels[ij[ok, 0], ij[ok, 1]]
        todo = np.flatnonzero(out == 0)
        if len(todo):
            reach = int(math.ceil(max(self.margin) / self.res)) + 2
            offs = np.arange(-reach, reach + 1)
            grid = np.stack(np.meshgrid(offs, offs, indexing="ij"), -1).reshape(-1, 2)
            grid = grid[np.argsort((grid**2).sum(axis=1), kind="stable")]
            for k in todo:
                cand = ij[k] + grid
                cand = cand[self.on_raster(cand)]
                cand = cand[self.free_px[cand[:, 0], cand[:, 1]]]
                if not len(cand):
                    continue
                seen = self.line_of_sight(np.broadcast_to(flat[k], (len(cand), 2)),
                                          self.px_centre(cand))
                if seen.any():
                    r, c = cand[int(np.argmax(seen))]
                    out[k] = self.labels[r, c]
        return out.reshape(xy.shape[:-1])

    def nearest_free(self, xy) -> np.ndarray:
        """World centre of the free pixel nearest to a world point, ``(2,)`` (it keeps the
        clearances exactly)."""
        if self._nearest is None:
            from scipy import ndimage

            _, idx = ndimage.distance_transform_edt(~self.free_px, return_indices=True)
            self._nearest = np.stack(idx, axis=-1).astype(np.int32)
        ij = np.clip(self.pixel_of(xy), 0, np.array(self.shape) - 1)
        return self.px_centre(self._nearest[ij[0], ij[1]])

    def free_pixel_centres(self) -> np.ndarray:
        """``(M, 2)`` world centres of every free pixel, row-major."""
        return self.px_centre(np.argwhere(self.free_px))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, 2)`` world points drawn uniformly over the free pixels (anywhere in a pixel), each
        keeping the clearances exactly (redrawn at the pixel centre otherwise)."""
        free = np.argwhere(self.free_px)
        pick = free[rng.integers(len(free), size=int(n))]
        pts = self.to_world(pick + rng.uniform(0.0, 1.0, size=(int(n), 2)))
        bad = ~self.geometry.fits(pts, self.clearance, self.hole_clearance)
        pts[bad] = self.px_centre(pick[bad])
        return pts

    def neck_chains(self, step: float | None = None, reach: float | None = None) -> np.ndarray:
        """``(M, 2)`` points along every narrow neck's passage: its middle and points every
        ``step`` metres (default the clearance / 2) either way along the passage, up to ``reach``
        (default 3 clearances), as far as each keeps the clearances and sees the previous one.
        Uniform samples almost never land in a sub-millimetre passage; these do."""
        pts, axes = self.info.get("neck_points"), self.info.get("neck_axes")
        if pts is None or not len(pts):
            return np.zeros((0, 2))
        step = float(step) if step is not None else max(self.clearance, 1e-3) / 2.0
        reach = float(reach) if reach is not None else 3.0 * max(self.clearance, 1e-3)
        out = [pts]
        for sign in (1.0, -1.0):
            prev, alive = pts.copy(), np.ones(len(pts), dtype=bool)
            for k in range(1, int(reach / step) + 1):
                q = pts + sign * k * step * axes
                alive &= self.is_free(q)
                alive[alive] = self.line_of_sight(prev[alive], q[alive])
                if not alive.any():
                    break
                out.append(q[alive])
                prev = np.where(alive[:, None], q, prev)
        return np.vstack(out)

    def describe(self) -> str:
        """One line for logs and reports."""
        neck = self.info.get("narrowest_neck")
        return (f"C-space of {self.maze.name!r}: clearance {self.clearance * 1000:.3g} mm, hole "
                f"clearance {self.hole_clearance * 1000:.3g} mm, raster {self.shape[1]} x "
                f"{self.shape[0]} of {self.res * 1000:.3g} mm"
                + (f", narrowest neck {neck * 1000:.3g} mm" if neck else ""))


def point_problem(cspace: CSpace, xy, what: str) -> str | None:
    """Why a query point cannot hold the ball centre at all (outside, in a wall, over a hole),
    or None. A point in the clearance band is not a problem here (see ``WaypointGraph.plan``)."""
    g = cspace.geometry
    p = np.asarray(xy, dtype=float)
    hw, hh = g.half
    name = f"{what} ({p[0]:.4f}, {p[1]:.4f}) m"
    if not bool(g.contains(p)):
        return f"{name} is outside the board (|x| <= {hw:.4f}, |y| <= {hh:.4f})"
    if float(g.wall_distance(p, edge=False)) <= EPS and len(g.walls):
        return f"{name} is inside a wall"
    k = int(g.hole_at(p))
    if k >= 0:
        kind = f"hole {k}" if k < len(g.holes) else f"square hole {k - len(g.holes)}"
        return f"{name} is inside a hole ({kind})"
    return None
