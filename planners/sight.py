"""Certified line of sight on the C-space raster: a fast, conservative test for path shortcutting.

Pulling a path tight (:meth:`planners.WaypointGraph.shortcut`) asks hundreds of "is this segment
clear?" questions per query. Asked of the exact engine (:meth:`maze.geometry.Geometry.
segment_clear`) one small batch at a time, each costs 0.1-0.7 ms of call overhead, and a query
on a real board took 100-500 ms. This module answers them from the working raster instead, in
one compiled call per batch, and only ever answers "clear" when the exact answer is "clear":

- :func:`planners.cspace.fit_pixels` keeps a pixel free only if its centre keeps the clearances
  plus the curvature margin, so that *every point of the square between four free pixel
  centres keeps the clearances exactly* (its docstring gives the argument). Call such a square
  a certified cell.
- A segment that runs through certified cells only is exactly clear. :func:`certify` walks the
  cells a segment crosses (Amanatides & Woo's traversal; where it passes a cell corner, both
  side cells must be certified too) and says True only then.

A False is not a "blocked": near an obstacle, in a neck narrower than two pixels, or at a point
off the lattice of certified cells the test gives up. The shortcut then keeps the graph's own
segments there (checked exactly when the graph was built), and the plan is checked once more
with the exact engine before it is returned, so nothing here can let a path through a wall.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planners.cspace import CSpace

JUMP_SLACK = 1.5  # cells: what a jump keeps below the distance field (two half-diagonals)


@njit(cache=True)
def _clear_one(r0: float, c0: float, r1: float, c1: float, cells: np.ndarray,
               room: np.ndarray) -> bool:
    """Whether the segment ``(r0, c0) -> (r1, c1)`` (cell units) runs through certified cells
    only (``cells[i, j]`` covers ``[i, i + 1] x [j, j + 1]``).

    Cell by cell (Amanatides & Woo's traversal; through a corner both side cells must be
    certified too), except where ``room`` (each cell centre's distance to the nearest
    uncertified cell centre, cells) says that every cell within ``room - JUMP_SLACK`` of the
    current point is certified: there the walk jumps that far along the segment.
    """
    rows, cols = cells.shape
    ie, je = int(np.floor(r1)), int(np.floor(c1))
    if ie < 0 or je < 0 or ie >= rows or je >= cols:
        return False
    dr, dc = r1 - r0, c1 - c0
    length = np.sqrt(dr * dr + dc * dc)
    if length == 0.0:
        return cells[ie, je]
    ur, uc = dr / length, dc / length
    si = 1 if ur > 0 else -1
    sj = 1 if uc > 0 else -1
    inf = 1e300
    tie = 1e-12
    t = 0.0  # how far along the segment, cells
    while True:
        pr, pc = r0 + ur * t, c0 + uc * t
        i, j = int(np.floor(pr)), int(np.floor(pc))
        if i < 0 or j < 0 or i >= rows or j >= cols or not cells[i, j]:
            return False
        if i == ie and j == je:
            return True
        jump = room[i, j] - JUMP_SLACK
        if jump >= 2.0:
            t += jump
            if t >= length:
                return True  # the end lies within the jump's reach: its cell is certified
            continue
        # cell by cell from (pr, pc), until the end or a cell with room to jump again
        t_r = ((i + 1 - pr) / ur if ur > 0 else (i - pr) / ur) if ur != 0 else inf
        t_c = ((j + 1 - pc) / uc if uc > 0 else (j - pc) / uc) if uc != 0 else inf
        d_r = abs(1.0 / ur) if ur != 0 else inf
        d_c = abs(1.0 / uc) if uc != 0 else inf
        went = 0.0
        while True:
            if t_r < t_c - tie:
                i += si
                went = t_r
                t_r += d_r
            elif t_c < t_r - tie:
                j += sj
                went = t_c
                t_c += d_c
            else:  # through a corner: the two side cells touch the segment too
                if not (0 <= i + si < rows and 0 <= j + sj < cols):
                    return False
                if not (cells[i + si, j] and cells[i, j + sj]):
                    return False
                i += si
                j += sj
                went = t_r
                t_r += d_r
                t_c += d_c
            if t + went > length + 1e-9:
                return False  # past the end without reaching its cell (rounding): give up
            if i < 0 or j < 0 or i >= rows or j >= cols or not cells[i, j]:
                return False
            if i == ie and j == je:
                return True
            if room[i, j] - JUMP_SLACK >= 2.0:
                t += went + 1e-9  # just inside the new cell: jump from there
                break


@njit(cache=True)
def _clear_many(a: np.ndarray, b: np.ndarray, cells: np.ndarray, room: np.ndarray
                ) -> np.ndarray:
    out = np.zeros(a.shape[0], dtype=np.bool_)
    for k in range(a.shape[0]):
        out[k] = _clear_one(a[k, 0], a[k, 1], b[k, 0], b[k, 1], cells, room)
    return out


@njit(cache=True)
def _skip(path: np.ndarray, cells: np.ndarray, room: np.ndarray, window: int) -> np.ndarray:
    """Greedy skipping in cell units: from each kept point to the farthest later point among
    the next ``window`` (doubled while the farthest is in view) that is certified in view."""
    n = path.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    keep[0] = True
    i = 0
    while i < n - 1:
        w = window
        nxt = i + 1
        while True:
            far = min(i + 1 + w, n - 1)
            if far >= i + 2 and far < n - 1 and _clear_one(path[i, 0], path[i, 1], path[far, 0],
                                                           path[far, 1], cells, room):
                w *= 2
                continue
            for j in range(far, i + 1, -1):
                if _clear_one(path[i, 0], path[i, 1], path[j, 0], path[j, 1], cells, room):
                    nxt = j
                    break
            break
        i = nxt
        keep[i] = True
    return keep


class Sight:
    """Certified line of sight of one C-space (see the module's text).

    Args:
        cspace: the C-space whose free pixels certify the cells.

    Attributes:
        cells: ``(Hp - 1, Wp - 1)`` bool, True where the square between four free pixel centres
            keeps the clearances everywhere.
        room: ``(Hp - 1, Wp - 1)`` float, each cell's distance to the nearest uncertified cell
            (centre to centre, cells): the walk jumps where it is large.
    """

    def __init__(self, cspace: CSpace) -> None:
        import cv2

        f = cspace.free_px
        self.cspace = cspace
        self.cells = np.ascontiguousarray(f[:-1, :-1] & f[1:, :-1] & f[:-1, 1:] & f[1:, 1:])
        # each certified cell's distance to the nearest uncertified one (and to the raster's
        # edge, which counts as uncertified), centre to centre, cells: OpenCV's exact Euclidean
        # transform (DIST_MASK_PRECISE), a tenth of scipy's time on a real board's raster
        room = cv2.distanceTransform(np.pad(self.cells, 1).astype(np.uint8), cv2.DIST_L2,
                                     cv2.DIST_MASK_PRECISE)
        self.room = np.ascontiguousarray(room[1:-1, 1:-1], dtype=np.float64)

    def cell_coords(self, xy) -> np.ndarray:
        """World points ``(..., 2)`` in cell units ``(..., 2)`` (row, col)."""
        return self.cspace.to_px(np.asarray(xy, dtype=float)) - 0.5

    def world(self, rc) -> np.ndarray:
        """Cell units ``(..., 2)`` back to world points ``(..., 2)``, metres."""
        return self.cspace.to_world(np.asarray(rc, dtype=float) + 0.5)

    def certify_cells(self, a, b) -> np.ndarray:
        """:meth:`certify` of segments given in cell units ``(N, 2)`` each."""
        a = np.ascontiguousarray(a, dtype=float).reshape(-1, 2)
        b = np.ascontiguousarray(b, dtype=float).reshape(-1, 2)
        return _clear_many(a, b, self.cells, self.room)

    def certify(self, a, b) -> np.ndarray:
        """``(N,)`` bool: True only where the segment ``a -> b`` (world ``(N, 2)`` each,
        broadcast) is exactly clear at the C-space's clearances."""
        a, b = np.broadcast_arrays(np.atleast_2d(np.asarray(a, dtype=float)),
                                   np.atleast_2d(np.asarray(b, dtype=float)))
        if not len(a):
            return np.zeros(0, dtype=bool)
        return self.certify_cells(self.cell_coords(a), self.cell_coords(b))

    def skip_cells(self, path, window: int = 8) -> np.ndarray:
        """Greedy skipping of a path in cell units ``(K, 2)``: the points kept (the first and
        last always), each jump certified. The window doubles while its farthest point is in
        view, so its start only sets how many blocked jumps are tried (8: the same paths as 32
        on the real boards, a third faster)."""
        path = np.ascontiguousarray(path, dtype=float)
        return path[_skip(path, self.cells, self.room, int(window))].copy()

    def skip(self, path, window: int = 8) -> np.ndarray:
        """The points of a world path ``(K, 2)`` that greedy skipping keeps, as
        :meth:`planners.WaypointGraph.shortcut` does with the exact engine, each jump
        certified."""
        path = np.asarray(path, dtype=float)
        keep = _skip(np.ascontiguousarray(self.cell_coords(path)), self.cells, self.room,
                     int(window))
        return path[keep].copy()
