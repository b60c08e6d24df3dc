"""A mask of a rectilinear board -> few axis-aligned rectangles with sub-pixel edges.

A board's walls are axis-aligned strips, so in the rectified picture (board plane, metric pixels)
their edges are straight lines along the raster's rows and columns. The edges are found as the
columns (rows) where many pixels change between inside and outside; those lines cut the
playing area into a non-uniform grid whose cells are wholly inside or outside, each cell is
judged by the share of its pixels inside, and :func:`maze.geometry.merge_cells` covers the
inside cells with few rectangles. Each line's position is then refined to a fraction of a
pixel: the median, over the pixels along it, of where the soft mask (the share of each pixel
covered) crosses one half.
"""

from __future__ import annotations

import numpy as np

from maze.geometry import merge_cells


def _lines(binary: np.ndarray, soft: np.ndarray, valid: np.ndarray, min_run: int
           ) -> np.ndarray:
    """Sub-pixel positions of the edge lines between columns of ``binary`` (raster units:
    column boundary ``j`` lies at ``j``), including the raster's two ends."""
    change = (binary[:, 1:] != binary[:, :-1]) & valid[:, 1:] & valid[:, :-1]
    counts = change.sum(axis=0)  # boundary j + 1 lies between columns j and j + 1
    strong = np.flatnonzero(counts >= min_run) + 1
    cols = binary.shape[1]
    lines = [0.0, float(cols)]
    if len(strong):
        groups = np.split(strong, np.flatnonzero(np.diff(strong) > 2) + 1)
        for g in groups:
            w = counts[g - 1].astype(float)
            centre = float((g * w).sum() / w.sum())
            lines.append(_refine(soft, change, g, centre))
    lines = np.unique(np.round(np.asarray(lines), 6))
    # Lines closer than a pixel are one edge seen twice.
    keep = [lines[0]]
    for x in lines[1:]:
        if x - keep[-1] < 1.0:
            if x == cols:
                keep[-1] = float(cols)
            elif keep[-1] != 0.0:
                keep[-1] = (keep[-1] + x) / 2
        else:
            keep.append(x)
    return np.asarray(keep)


def _refine(soft: np.ndarray, change: np.ndarray, group: np.ndarray, centre: float) -> float:
    """Median 0.5-crossing of ``soft`` along the rows that change at the boundaries ``group``."""
    cols = soft.shape[1]
    rows = np.flatnonzero(change[:, group - 1].any(axis=1))
    if not len(rows):
        return centre
    j0 = max(int(group.min()) - 2, 1)
    j1 = min(int(group.max()) + 2, cols - 1)
    seg = soft[rows, j0 - 1:j1 + 1]  # pixels j0-1 .. j1 (centres at j + 0.5)
    a, b = seg[:, :-1], seg[:, 1:]
    cross = (a - 0.5) * (b - 0.5) <= 0
    cross &= a != b
    out = []
    for r in range(len(rows)):
        k = np.flatnonzero(cross[r])
        if len(k) != 1:
            continue
        k = int(k[0])
        frac = (0.5 - a[r, k]) / (b[r, k] - a[r, k])
        out.append(j0 - 1 + k + 0.5 + frac)
    if not out:
        return centre
    x = float(np.median(out))
    return x if abs(x - centre) <= 1.5 else centre


def rectangles(binary: np.ndarray, soft: np.ndarray, valid: np.ndarray | None = None,
               min_run: int = 8, min_size: float = 2.0,
               guides: tuple[np.ndarray, np.ndarray] | None = None
               ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Cover ``binary`` with few axis-aligned rectangles whose edges sit at sub-pixel lines.

    Args:
        binary: ``(rows, cols)`` bool, True inside.
        soft: ``(rows, cols)`` float coverage in ``[0, 1]`` (``binary`` is ``soft > 0.5``).
        valid: ``(rows, cols)`` bool, False where a pixel is unknown (hidden): it neither makes
            an edge nor counts in a cell's vote.
        min_run: pixels of edge a line needs.
        min_size: rectangles narrower than this (pixels) are dropped.
        guides: extra ``(x_lines, y_lines)`` (raster units) to cut the grid at as well.

    Returns:
        ``(K, 4)`` float rectangles ``(c0, r0, c1, r1)`` in raster units (column and row
        boundaries, ``c0 < c1``, ``r0 < r1``), and the lines ``(x_lines, y_lines)`` used.
    """
    binary = np.asarray(binary, bool)
    soft = np.asarray(soft, float)
    valid = np.ones_like(binary) if valid is None else np.asarray(valid, bool)
    xs = _lines(binary, soft, valid, min_run)
    ys = _lines(binary.T, soft.T, valid.T, min_run)
    if guides is not None:
        xs = _merge_lines(xs, guides[0])
        ys = _merge_lines(ys, guides[1])
    if not binary.any():
        return np.zeros((0, 4)), (xs, ys)
    # Vote per cell of the non-uniform grid with integral images (known pixels only).
    inside = np.pad((binary & valid).astype(np.float64), ((1, 0), (1, 0))).cumsum(0).cumsum(1)
    known = np.pad(valid.astype(np.float64), ((1, 0), (1, 0))).cumsum(0).cumsum(1)
    ci = np.clip(np.rint(xs).astype(int), 0, binary.shape[1])
    ri = np.clip(np.rint(ys).astype(int), 0, binary.shape[0])

    def box_sum(table: np.ndarray) -> np.ndarray:
        t = table[np.ix_(ri, ci)]
        return t[1:, 1:] - t[:-1, 1:] - t[1:, :-1] + t[:-1, :-1]

    n_in, n_known = box_sum(inside), box_sum(known)
    cells = (n_known > 0) & (n_in > 0.5 * np.maximum(n_known, 1e-9))
    # A cell hidden whole (plate behind a wall) continues what lies beside it: inside when a
    # seen 4-neighbour is inside.
    hidden = n_known == 0
    if hidden.any():
        seen_in = np.pad(cells & ~hidden, 1)
        beside = seen_in[:-2, 1:-1] | seen_in[2:, 1:-1] | seen_in[1:-1, :-2] | seen_in[1:-1, 2:]
        cells |= hidden & beside
    rects = merge_cells(cells)
    if not len(rects):
        return np.zeros((0, 4)), (xs, ys)
    r0, c0, r1, c1 = rects.T
    out = np.column_stack([xs[c0], ys[r0], xs[c1], ys[r1]])
    size = np.minimum(out[:, 2] - out[:, 0], out[:, 3] - out[:, 1])
    return out[size >= min_size], (xs, ys)


def _merge_lines(a: np.ndarray, b: np.ndarray, tol: float = 1.0) -> np.ndarray:
    """Union of two sorted line sets; lines of ``b`` within ``tol`` of one of ``a`` dropped."""
    b = np.asarray(b, float)
    if not len(b):
        return a
    far = np.abs(b[:, None] - a[None]).min(axis=1) > tol
    return np.unique(np.concatenate([a, b[far]]))
