"""Configuration space of the ball: the free floor eroded by the ball's clearance.

Every planner works on one :class:`CSpace`: a fine raster of the board (default 10 pixels per
2 cm cell, i.e. 2 mm pixels) whose free pixels are the places the ball *centre* may occupy
without touching a wall or a hole. Waypoints are put on free pixels and edges are accepted only
when the straight segment between them stays on free pixels (line of sight with clearance, the
notion of reference, section 4.1.4 "Line-Of-Sight", applied to the ball rather than a point).

A pixel is free when the distance from its centre to the nearest obstacle pixel, minus half a
pixel (centre to edge), is at least the clearance. By default the distance is the chessboard
(Chebyshev) one: obstacles grow by a square, which is exact for square pixels, never lets the
ball closer than ``clearance`` to a wall (Euclidean distance >= Chebyshev distance), and keeps the
C-space rectilinear like the block maze, so the rectangles of algorithm 2 tile it without slivers
around wall corners. ``metric="disc"`` uses the Euclidean distance instead (the exact C-space of
a round ball, optimistic by at most 0.21 pixel next to a wall corner, which the default 1 mm
margin absorbs). Segments are sampled every half pixel; the margin also covers that.
"""

from __future__ import annotations

import cv2
import numpy as np

from maze.layout import Maze

DEFAULT_CLEARANCE = 0.00735  # metres: steel ball radius 6.35 mm + 1 mm margin
DEFAULT_PX_PER_CELL = 10
_STEP_PX = 0.5  # line-of-sight sampling step along a segment, pixels


class CSpace:
    """The free space of the ball centre on a fine raster of a maze.

    Args:
        maze: the layout.
        clearance: metres the ball centre keeps from walls and holes (>= 0).
        px_per_cell: raster pixels per maze cell (>= 2).
        metric: ``"square"`` (obstacles grown by a square of half-side ``clearance``: the
            C-space stays rectilinear like the block maze, and is a subset of the exact one) or
            ``"disc"`` (grown by a disc: the exact C-space of a round ball).

    Attributes:
        maze: the layout.
        clearance: metres.
        metric: ``"square"`` or ``"disc"``.
        px_per_cell: pixels per cell.
        px: pixel edge, metres.
        shape: ``(Hp, Wp)`` raster shape.
        free_px: ``(Hp, Wp)`` bool, True where the ball centre may be.
        dist_px: ``(Hp, Wp)`` float32, distance from each pixel centre to the nearest obstacle
            edge, pixels (0 on obstacles).
        labels: ``(Hp, Wp)`` int32 4-connected component of each free pixel (0 = not free).
        n_components: number of free components.
    """

    def __init__(
        self, maze: Maze, clearance: float = DEFAULT_CLEARANCE,
        px_per_cell: int = DEFAULT_PX_PER_CELL, metric: str = "square",
    ) -> None:
        if not np.isfinite(clearance) or clearance < 0:
            raise ValueError(f"clearance must be a non-negative number of metres, got {clearance}")
        if int(px_per_cell) != px_per_cell or px_per_cell < 2:
            raise ValueError(f"px_per_cell must be an integer >= 2, got {px_per_cell}")
        if metric not in ("square", "disc"):
            raise ValueError(f"metric must be 'square' or 'disc', got {metric!r}")
        self.maze = maze
        self.metric = metric
        self.clearance = float(clearance)
        self.px_per_cell = int(px_per_cell)
        self.px = maze.cell_size / self.px_per_cell
        floor = maze.raster(self.px_per_cell) == 255
        # Pad by one obstacle pixel so the board's edge counts as a wall even without a border.
        padded = np.pad(floor, 1, constant_values=False).astype(np.uint8)
        kind = cv2.DIST_C if metric == "square" else cv2.DIST_L2
        dist = cv2.distanceTransform(padded, kind, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
        self.dist_px = np.where(floor, dist - 0.5, 0.0).astype(np.float32)
        self.free_px = floor & (self.dist_px >= self.clearance / self.px)
        self.shape = self.free_px.shape
        n, labels = cv2.connectedComponents(self.free_px.astype(np.uint8), connectivity=4)
        self.labels = labels.astype(np.int32)
        self.n_components = int(n) - 1
        if self.n_components == 0:
            raise ValueError(
                f"layout {maze.name!r} leaves no room for a ball centre with clearance "
                f"{clearance * 1000:.2f} mm"
            )
        self._nearest: np.ndarray | None = None

    # ------------------------------------------------------------------ transforms
    def to_px(self, xy) -> np.ndarray:
        """World ``(..., 2)`` metres -> continuous raster ``(..., 2)`` (row, col) in pixels.

        Pixel ``(i, j)`` covers ``[i, i + 1) x [j, j + 1)``; its centre is ``(i + 0.5, j + 0.5)``.
        """
        xy = np.asarray(xy, dtype=float)
        hp, wp = self.shape
        col = xy[..., 0] / self.px + wp / 2.0
        row = hp / 2.0 - xy[..., 1] / self.px
        return np.stack([row, col], axis=-1)

    def to_world(self, rc) -> np.ndarray:
        """Continuous raster ``(..., 2)`` (row, col) -> world ``(..., 2)`` metres."""
        rc = np.asarray(rc, dtype=float)
        hp, wp = self.shape
        return np.stack([(rc[..., 1] - wp / 2.0) * self.px, (hp / 2.0 - rc[..., 0]) * self.px],
                        axis=-1)

    def px_centre(self, ij) -> np.ndarray:
        """World centre(s) of integer pixel(s) ``(..., 2)`` (row, col)."""
        return self.to_world(np.asarray(ij, dtype=float) + 0.5)

    def pixel_of(self, xy) -> np.ndarray:
        """Integer pixel(s) ``(..., 2)`` containing world point(s); may lie off the raster."""
        return np.floor(self.to_px(xy)).astype(int)

    # ------------------------------------------------------------------ queries
    def on_raster(self, ij) -> np.ndarray:
        """Whether integer pixel(s) ``(..., 2)`` lie on the raster."""
        ij = np.asarray(ij)
        return (ij[..., 0] >= 0) & (ij[..., 0] < self.shape[0]) & (ij[..., 1] >= 0) & (
            ij[..., 1] < self.shape[1])

    def is_free(self, xy) -> np.ndarray | bool:
        """Whether world point(s) ``(..., 2)`` lie on a free pixel; off the board is not free."""
        xy = np.asarray(xy, dtype=float)
        ij = self.pixel_of(xy.reshape(-1, 2))
        ok = self.on_raster(ij)
        out = np.zeros(len(ij), dtype=bool)
        out[ok] = self.free_px[ij[ok, 0], ij[ok, 1]]
        return bool(out[0]) if xy.ndim == 1 else out.reshape(xy.shape[:-1])

    def component(self, xy) -> np.ndarray:
        """Free component label of world point(s) ``(..., 2)``; 0 when not on a free pixel."""
        ij = self.pixel_of(np.asarray(xy, dtype=float).reshape(-1, 2))
        ok = self.on_raster(ij)
        out = np.zeros(len(ij), dtype=np.int32)
        out[ok] = self.labels[ij[ok, 0], ij[ok, 1]]
        return out.reshape(np.shape(xy)[:-1])

    def nearest_free(self, xy) -> np.ndarray:
        """World centre of the free pixel nearest to a world point on the board, ``(2,)``."""
        if self._nearest is None:
            from scipy import ndimage

            _, idx = ndimage.distance_transform_edt(~self.free_px, return_indices=True)
            self._nearest = np.stack(idx, axis=-1).astype(np.int32)
        ij = np.clip(self.pixel_of(xy), 0, np.array(self.shape) - 1)
        return self.px_centre(self._nearest[ij[0], ij[1]])

    def free_pixel_centres(self) -> np.ndarray:
        """``(M, 2)`` world centres of every free pixel, row-major."""
        return self.px_centre(np.argwhere(self.free_px))

    def line_of_sight(self, a, b) -> np.ndarray | bool:
        """Whether straight segments ``a -> b`` stay on free pixels (clearance kept).

        Args:
            a: ``(2,)`` or ``(N, 2)`` world start points, metres.
            b: ``(2,)`` or ``(N, 2)`` world end points (broadcast against ``a``).

        Returns:
            bool, or ``(N,)`` bool array. Segments are sampled every half pixel, endpoints
            included; one implementation, vectorised over all segments at once.
        """
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        scalar = a.ndim == 1 and b.ndim == 1
        a, b = np.broadcast_arrays(a.reshape(-1, 2), b.reshape(-1, 2))
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        pa, pb = self.to_px(a), self.to_px(b)
        length = np.linalg.norm(pb - pa, axis=1)
        counts = np.ceil(length / _STEP_PX).astype(np.int64) + 1
        seg = np.repeat(np.arange(len(a)), counts)
        starts = np.cumsum(counts) - counts
        k = np.arange(len(seg)) - starts[seg]
        t = k / np.maximum(counts[seg] - 1, 1)
        pts = pa[seg] + (pb - pa)[seg] * t[:, None]
        ij = np.floor(pts).astype(np.int64)
        ok = self.on_raster(ij)
        hit = np.zeros(len(seg), dtype=bool)
        hit[ok] = ~self.free_px[ij[ok, 0], ij[ok, 1]]
        hit |= ~ok
        blocked = np.bincount(seg, weights=hit, minlength=len(a)) > 0
        out = ~blocked
        return bool(out[0]) if scalar else out
