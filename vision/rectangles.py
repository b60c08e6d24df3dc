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
from scipy import ndimage

from maze.geometry import merge_cells

MERGE_PX = 0.4  # px: edge segments whose sub-pixel positions agree this closely are one line
STEP_PX = 0.25  # px: a jump of an edge's position along it this large starts a new segment


def _lines(binary: np.ndarray, soft: np.ndarray, valid: np.ndarray, min_run: int
           ) -> np.ndarray:
    """Sub-pixel positions of the edge lines between columns of ``binary`` (raster units:
    column boundary ``j`` lies at ``j``), including the raster's two ends.

    Boundaries where at least ``min_run`` pixels change are grouped (an edge near a pixel
    boundary changes on either side of it from row to row). In each row of a group the edge
    lies where the soft mask crosses one half (:func:`_crossings`); the rows are cut into
    segments where the rows stop or the position steps by more than :data:`STEP_PX` (the end
    of one wall beside the end of another, a wall's side and its neighbour's 0.4 mm apart),
    and each segment of at least ``min_run`` rows gets its own line at its median crossing.
    Lines that agree within :data:`MERGE_PX` are one.
    """
    change = (binary[:, 1:] != binary[:, :-1]) & valid[:, 1:] & valid[:, :-1]
    counts = change.sum(axis=0)  # boundary j + 1 lies between columns j and j + 1
    strong = np.flatnonzero(counts >= min_run) + 1
    cols = binary.shape[1]
    found: list[tuple[float, int]] = []
    if len(strong):
        for g in np.split(strong, np.flatnonzero(np.diff(strong) > 2) + 1):
            rows = np.flatnonzero(change[:, g - 1].any(axis=1))
            x = _crossings(soft, rows, int(g.min()), int(g.max()))
            segments = _segments(rows, x, min_run)
            if not segments:
                w = counts[g - 1].astype(float)
                found.append((float((g * w).sum() / w.sum()), len(rows)))
            found.extend(segments)
    found.sort()
    merged: list[list[float]] = []  # [position, weight]
    for x, n in found:
        if merged and x - merged[-1][0] < MERGE_PX:
            p, m = merged[-1]
            merged[-1] = [(p * m + x * n) / (m + n), m + n]
        else:
            merged.append([x, n])
    inner = [x for x, _ in merged if 0.5 <= x <= cols - 0.5]
    return np.unique(np.round(np.asarray([0.0, *inner, float(cols)]), 6))


def _crossings(soft: np.ndarray, rows: np.ndarray, b0: int, b1: int) -> np.ndarray:
    """``(len(rows),)`` where ``soft`` crosses one half in each row near the column boundaries
    ``b0..b1`` (raster units; NaN where a row crosses it not exactly once there)."""
    cols = soft.shape[1]
    j0, j1 = max(b0 - 2, 1), min(b1 + 2, cols - 1)
    seg = soft[rows, j0 - 1:j1 + 1]  # pixels j0-1 .. j1 (centres at j + 0.5)
    a, b = seg[:, :-1], seg[:, 1:]
    cross = ((a - 0.5) * (b - 0.5) <= 0) & (a != b)
    one = cross.sum(axis=1) == 1
    k = np.argmax(cross, axis=1)
    r = np.arange(len(rows))
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (0.5 - a[r, k]) / (b[r, k] - a[r, k])
    return np.where(one, j0 - 1 + k + 0.5 + frac, np.nan)


def _segments(rows: np.ndarray, x: np.ndarray, min_run: int) -> list[tuple[float, int]]:
    """Cut an edge's rows into straight segments; ``(median position, rows)`` of each long one.

    Args:
        rows: ``(N,)`` increasing row indices where the edge was seen.
        x: ``(N,)`` its sub-pixel position in each (NaN: not measured there).
        min_run: rows a segment needs.
    """
    ok = np.isfinite(x)
    rows, x = rows[ok], x[ok]
    if len(x) < min_run:
        return []
    # A running median over 5 rows sees a step, not a noisy pixel.
    pad = np.pad(x, 2, mode="edge")
    smooth = np.median(np.lib.stride_tricks.sliding_window_view(pad, 5), axis=1)
    cut = (np.diff(rows) > 2) | (np.abs(np.diff(smooth)) > STEP_PX)
    out = []
    for idx in np.split(np.arange(len(x)), np.flatnonzero(cut) + 1):
        if len(idx) >= min_run:
            out.append((float(np.median(x[idx])), len(idx)))
    return out


def rectangles(binary: np.ndarray, soft: np.ndarray, valid: np.ndarray | None = None,
               min_run: int = 8, min_size: float = 2.0,
               guides: tuple[np.ndarray, np.ndarray] | None = None,
               across: np.ndarray | None = None
               ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Cover ``binary`` with few axis-aligned rectangles whose edges sit at sub-pixel lines.

    Args:
        binary: ``(rows, cols)`` bool, True inside.
        soft: ``(rows, cols)`` float coverage in ``[0, 1]`` (``binary`` is ``soft > 0.5``).
        valid: ``(rows, cols)`` bool, False where a pixel is unknown (hidden): it neither makes
            an edge nor counts in a cell's vote.
        min_run: pixels of edge a line needs.
        min_size: connected parts narrower than this (pixels) are dropped.
        guides: extra ``(x_lines, y_lines)`` (raster units) to cut the grid at as well.
        across: ``(rows, cols)`` int8, for unknown pixels the direction their content is
            continued from: 1 from larger columns, 2 from smaller columns, 3 from smaller
            rows, 4 from larger rows, 0: inside only between known inside cells on both
            sides. A grid cell unknown whole takes the state of the first known cell that
            way; without ``across`` it is inside when a known neighbour is.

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
    _thin_votes(soft, valid, xs, ys, ci, ri, n_in, n_known)
    cells = (n_known > 0) & (n_in > 0.5 * np.maximum(n_known, 1e-9))
    # A cell hidden whole (plate behind a wall) continues what lies beside it: inside when a
    # seen 4-neighbour is inside.
    hidden = n_known == 0
    if hidden.any():
        seen_in = np.pad(cells & ~hidden, 1)
        beside = seen_in[:-2, 1:-1] | seen_in[2:, 1:-1] | seen_in[1:-1, :-2] | seen_in[1:-1, 2:]
        code = np.zeros(cells.shape, np.int8)
        if across is not None:
            votes = [box_sum(np.pad((across == k).astype(np.float64), ((1, 0), (1, 0))
                                    ).cumsum(0).cumsum(1)) for k in range(1, 5)]
            share = np.stack(votes)
            code = np.where(share.max(axis=0) > 0, share.argmax(axis=0) + 1, 0).astype(np.int8)
        out = cells.copy()

        def seen_from(i: int, j: int, k: int) -> bool:
            """The first known cell from ``(i, j)`` in direction ``k``: inside?"""
            di, dj = STEPS[k]
            a, b = i + di, j + dj
            while 0 <= a < cells.shape[0] and 0 <= b < cells.shape[1] and hidden[a, b]:
                a, b = a + di, b + dj
            return bool(0 <= a < cells.shape[0] and 0 <= b < cells.shape[1] and cells[a, b])

        for i, j in zip(*np.nonzero(hidden), strict=True):
            if across is None:
                out[i, j] = beside[i, j]
            elif code[i, j] == 0:
                # Under the ball or the goal pad (on free plate): a wall only where one runs
                # through, known on both sides.
                out[i, j] = (seen_from(i, j, 1) and seen_from(i, j, 2)) or (
                    seen_from(i, j, 3) and seen_from(i, j, 4))
            else:
                out[i, j] = seen_from(i, j, int(code[i, j]))
        cells = out
    # Specks narrower than min_size are noise; a thin rectangle of a larger wall (a wall's end
    # a pixel beyond its neighbour's) is not: the test is on connected parts, not rectangles.
    parts, n = ndimage.label(cells)
    for k, sl in enumerate(ndimage.find_objects(parts), start=1):
        if min(xs[sl[1].stop] - xs[sl[1].start], ys[sl[0].stop] - ys[sl[0].start]) < min_size:
            cells[sl][parts[sl] == k] = False
    rects = merge_cells(cells)
    if not len(rects):
        return np.zeros((0, 4)), (xs, ys)
    r0, c0, r1, c1 = rects.T
    return np.column_stack([xs[c0], ys[r0], xs[c1], ys[r1]]), (xs, ys)


STEPS = {1: (0, 1), 2: (0, -1), 3: (-1, 0), 4: (1, 0)}  # across code -> (row, col) step
THIN_PX = 2.0  # px: a grid cell narrower than this is judged on its midline, not its pixels


def _sample(soft: np.ndarray, valid: np.ndarray, at: float, axis: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """``soft`` interpolated along the line ``x = at`` (``axis=1``) or ``y = at`` (``axis=0``)
    in raster units, and whether both pixels it mixes are known."""
    n = soft.shape[axis]
    u = min(max(at - 0.5, 0.0), n - 1.0)
    j = min(int(np.floor(u)), n - 2) if n > 1 else 0
    t = u - j
    take = (lambda k: soft[:, k]) if axis == 1 else (lambda k: soft[k, :])
    known = (lambda k: valid[:, k]) if axis == 1 else (lambda k: valid[k, :])
    k1 = min(j + 1, n - 1)
    return (1 - t) * take(j) + t * take(k1), known(j) & known(k1)


def _thin_votes(soft, valid, xs, ys, ci, ri, n_in, n_known) -> None:
    """Votes of the cells narrower than :data:`THIN_PX`, in place: two edge lines a pixel apart
    (one wall's end beside another's) leave a cell of a pixel or less between them, whose own
    pixels mix both sides; it is inside where the soft mask on its midline is over one half,
    which is where the nearer edge lies on its far side."""
    thin_x = np.flatnonzero(np.diff(xs) < THIN_PX)
    thin_y = np.flatnonzero(np.diff(ys) < THIN_PX)
    for k in thin_x:
        prof, ok = _sample(soft, valid, (xs[k] + xs[k + 1]) / 2, axis=1)
        c_in = np.concatenate([[0.0], np.cumsum((prof > 0.5) & ok)])
        c_ok = np.concatenate([[0.0], np.cumsum(ok)])
        n_in[:, k] = c_in[ri[1:]] - c_in[ri[:-1]]
        n_known[:, k] = c_ok[ri[1:]] - c_ok[ri[:-1]]
    for i in thin_y:
        prof, ok = _sample(soft, valid, (ys[i] + ys[i + 1]) / 2, axis=0)
        c_in = np.concatenate([[0.0], np.cumsum((prof > 0.5) & ok)])
        c_ok = np.concatenate([[0.0], np.cumsum(ok)])
        n_in[i, :] = c_in[ci[1:]] - c_in[ci[:-1]]
        n_known[i, :] = c_ok[ci[1:]] - c_ok[ci[:-1]]
        for k in thin_x:  # thin both ways: the soft mask at the cell's centre
            x, y = (xs[k] + xs[k + 1]) / 2, (ys[i] + ys[i + 1]) / 2
            prof, ok = _sample(soft, valid, x, axis=1)
            v, good = _sample(prof[:, None], ok[:, None], y, axis=0)
            n_in[i, k], n_known[i, k] = float(v[0] > 0.5 and good[0]), float(good[0])


def _merge_lines(a: np.ndarray, b: np.ndarray, tol: float = 1.0) -> np.ndarray:
    """Union of two sorted line sets; lines of ``b`` within ``tol`` of one of ``a`` dropped."""
    b = np.asarray(b, float)
    if not len(b):
        return a
    far = np.abs(b[:, None] - a[None]).min(axis=1) > tol
    return np.unique(np.concatenate([a, b[far]]))
