"""Compiled loops of the C-space raster and the rectangle decomposition (algorithm 2), with numba.

Filling the raster, growing a rectangle, walking its border and testing what a region's hub sees
are short sequential loops: in numpy each wall rectangle or region cost tens of microseconds of
interpreter overhead (2.8 s to fill the raster of a 300 x 300-cell maze's 12 000 wall
rectangles; 1.3 s for the 1 565 regions of a real-size board at 0.31 mm pixels); compiled they
cost microseconds. The loops follow :mod:`planners.cspace` and :mod:`planners.regions` step for
step; only the bookkeeping is here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


# ---------------------------------------------------------------------- the C-space raster
@njit(cache=True)
def _window(x0, y0, res, rows, cols, lo_x, lo_y, hi_x, hi_y):
    """:meth:`maze.geometry.Raster.window`: half-open pixel ranges whose centres may lie in
    the world box."""
    c0 = max(0, math.floor((lo_x - x0) / res - 0.5))
    c1 = min(cols, math.ceil((hi_x - x0) / res + 0.5))
    r0 = max(0, math.floor((y0 - hi_y) / res - 0.5))
    r1 = min(rows, math.ceil((y0 - lo_y) / res + 0.5))
    return r0, r1, c0, c1


@njit(cache=True)
def block_boxes(ok, x, y, x0, y0, res, boxes, clear, reach, side, pit, eps):
    """Clear ``ok`` (in place) where a pixel centre comes within ``clear`` of a box, or within
    ``reach`` of a box corner inside the corner's quadrant widened by ``side`` (the curvature
    margin of :func:`planners.cspace.fit_pixels`); ``pit`` also blocks a box's interior.

    Args:
        ok: ``(rows, cols)`` bool raster.
        x, y: pixel-centre world coordinates of the columns and rows, metres.
        x0, y0: the raster's left and top edges; ``res`` its pixel edge, metres.
        boxes: ``(K, 4)`` ``(x_min, y_min, x_max, y_max)`` metres.
    """
    rows, cols = ok.shape
    for k in range(boxes.shape[0]):
        bx0, by0, bx1, by1 = boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3]
        r0, r1, c0, c1 = _window(x0, y0, res, rows, cols, bx0 - reach, by0 - reach,
                                 bx1 + reach, by1 + reach)
        for i in range(r0, r1):
            ey = max(by0 - y[i], y[i] - by1)
            dy = max(ey, 0.0)
            for j in range(c0, c1):
                if not ok[i, j]:
                    continue
                ex = max(bx0 - x[j], x[j] - bx1)
                dx = max(ex, 0.0)
                blocked = math.hypot(dy, dx) < clear - eps
                if pit and ex < 0 and ey < 0:
                    blocked = True
                if ex > -side and ey > -side and math.hypot(ey, ex) < reach:
                    blocked = True
                if blocked:
                    ok[i, j] = False


@njit(cache=True)
def block_discs(ok, x, y, x0, y0, res, holes, clear, margin_of):
    """Clear ``ok`` (in place) where a pixel centre lies within a hole's disc grown by
    ``clear`` plus the curvature margin ``margin_of[k]`` of that disc (metres)."""
    rows, cols = ok.shape
    for k in range(holes.shape[0]):
        hx, hy, hr = holes[k, 0], holes[k, 1], holes[k, 2]
        reach = hr + clear + margin_of[k]
        r0, r1, c0, c1 = _window(x0, y0, res, rows, cols, hx - reach, hy - reach,
                                 hx + reach, hy + reach)
        for i in range(r0, r1):
            for j in range(c0, c1):
                d = math.hypot(y[i] - hy, x[j] - hx)
                if d < hr or d < reach:
                    ok[i, j] = False


# ---------------------------------------------------------------------- decomposition
@njit(cache=True)
def _grow(owner, r, c):
    """Rectangle grown around ``(r, c)`` over unclaimed pixels (owner == 0), one pixel per side
    per round; a side that cannot advance stops for good, and a side whose lateral sides have
    stopped stops where the new row would leave its corridor. Returns (r0, r1, c0, c1)."""
    h, w = owner.shape
    r0 = r1 = r
    c0 = c1 = c
    act = np.ones(4, dtype=np.bool_)  # up, down, left, right

    def avail(i, j):
        return 0 <= i < h and 0 <= j < w and owner[i, j] == 0

    while act[0] or act[1] or act[2] or act[3]:
        for side in range(4):
            if not act[side]:
                continue
            ok = True
            if side < 2:
                row = r0 - 1 if side == 0 else r1 + 1
                if row < 0 or row >= h:
                    ok = False
                else:
                    for j in range(c0, c1 + 1):
                        if owner[row, j] != 0:
                            ok = False
                            break
                    if ok and not (act[2] or act[3]) and avail(row, c0 - 1) and avail(row, c1 + 1):
                        ok = False
                if ok:
                    if side == 0:
                        r0 -= 1
                    else:
                        r1 += 1
            else:
                col = c0 - 1 if side == 2 else c1 + 1
                if col < 0 or col >= w:
                    ok = False
                else:
                    for i in range(r0, r1 + 1):
                        if owner[i, col] != 0:
                            ok = False
                            break
                    if ok and not (act[0] or act[1]) and avail(r0 - 1, col) and avail(r1 + 1, col):
                        ok = False
                if ok:
                    if side == 2:
                        c0 -= 1
                    else:
                        c1 += 1
            act[side] = ok
    return r0, r1, c0, c1


@njit(cache=True)
def _side_pixel(r0, r1, c0, c1, side, s):
    """Pixel ``s`` just outside side ``side`` of a rectangle and the rectangle's pixel beside
    it: (out_r, out_c, in_r, in_c)."""
    if side == 0:
        return r0 - 1, c0 + s, r0, c0 + s
    if side == 1:
        return r1 + 1, c0 + s, r1, c0 + s
    if side == 2:
        return r0 + s, c0 - 1, r0 + s, c0
    return r0 + s, c1 + 1, r0 + s, c1


@njit(cache=True)
def _side_length(r0, r1, c0, c1, side, h, w):
    if side == 0:
        return c1 - c0 + 1 if r0 - 1 >= 0 else 0
    if side == 1:
        return c1 - c0 + 1 if r1 + 1 < h else 0
    if side == 2:
        return r1 - r0 + 1 if c0 - 1 >= 0 else 0
    return r1 - r0 + 1 if c1 + 1 < w else 0


@njit(cache=True)
def _run_end(owner, r0, r1, c0, c1, side, s, n):
    """The owner of pixel ``s`` of a rectangle's outer side and the last index of the run of
    pixels with that same owner from ``s`` on."""
    a, b, _, _ = _side_pixel(r0, r1, c0, c1, side, s)
    lab = owner[a, b]
    e = s
    while e + 1 < n:
        a, b, _, _ = _side_pixel(r0, r1, c0, c1, side, e + 1)
        if owner[a, b] != lab:
            break
        e += 1
    return lab, e


@njit(cache=True)
def decompose(free, rand):
    """Algorithm 2 over a free-pixel raster.

    Two disjoint rectangles share at most one stretch of border, so every pair of touching
    regions gets one gateway: in the middle of that stretch, made by whichever of the two walks
    its border first.

    Args:
        free: ``(H, W)`` bool free pixels.
        rand: a uniform [0, 1) number: the first seed is the ``int(rand * n)``-th of the ``n``
            free pixels (row-major); every other component starts at its first pixel.

    Returns:
        ``(owner, rects, gates)``: ``(H, W)`` int32 region of each pixel (-1 blocked, regions
        from 0); ``(R, 4)`` int64 rectangles ``(r0, r1, c0, c1)`` inclusive; ``(G, 6)`` int64
        gateways ``(region_a, region_b, in_r, in_c, out_r, out_c)``: the pixel of ``a`` and the
        pixel of ``b`` on either side of the shared border.
    """
    h, w = free.shape
    owner = np.empty((h, w), np.int32)
    count = 0
    for i in range(h):
        for j in range(w):
            if free[i, j]:
                owner[i, j] = 0
                count += 1
            else:
                owner[i, j] = -1
    cap = 1024
    rects = np.zeros((cap, 4), np.int64)
    done = np.zeros(cap, np.bool_)  # the region walked its border (made its gateways)
    queue = np.zeros(cap, np.int64)
    gates = np.zeros((4096, 6), np.int64)
    n_reg = 0
    n_gate = 0
    first = True
    scan = 0  # every pixel before this row-major index is claimed or blocked
    while True:
        seed_r = seed_c = -1
        if first:  # the first seed is drawn at random among the free pixels
            u = int(rand * count)
            for i in range(h):
                if seed_r >= 0:
                    break
                for j in range(w):
                    if owner[i, j] == 0:
                        if u == 0:
                            seed_r, seed_c = i, j
                            break
                        u -= 1
            first = False
        else:  # other components: the first unclaimed pixel, row-major
            while scan < h * w and owner[scan // w, scan % w] != 0:
                scan += 1
            if scan < h * w:
                seed_r, seed_c = scan // w, scan % w
        if seed_r < 0:
            break
        # one region from the seed, then breadth-first from every new region's border
        r0, r1, c0, c1 = _grow(owner, seed_r, seed_c)
        if n_reg == len(rects):
            rects = np.concatenate((rects, np.zeros_like(rects)))
            queue = np.concatenate((queue, np.zeros_like(queue)))
            done = np.concatenate((done, np.zeros_like(done)))
        rects[n_reg, 0], rects[n_reg, 1], rects[n_reg, 2], rects[n_reg, 3] = r0, r1, c0, c1
        owner[r0:r1 + 1, c0:c1 + 1] = n_reg + 1
        n_reg += 1
        head = n_reg - 1
        tail = n_reg
        queue[head] = n_reg  # region ids in the queue are 1-based
        while head < tail:
            k = queue[head]
            head += 1
            q0, q1, p0, p1 = rects[k - 1, 0], rects[k - 1, 1], rects[k - 1, 2], rects[k - 1, 3]
            # seed new regions from runs of unclaimed pixels until none is left
            again = True
            while again:
                again = False
                for side in range(4):
                    n = _side_length(q0, q1, p0, p1, side, h, w)
                    s = 0
                    while s < n:
                        lab, e = _run_end(owner, q0, q1, p0, p1, side, s, n)
                        if lab == 0:
                            mr, mc, _, _ = _side_pixel(q0, q1, p0, p1, side, s + (e - s) // 2)
                            if owner[mr, mc] == 0:
                                a0, a1, b0, b1 = _grow(owner, mr, mc)
                                if n_reg == len(rects):
                                    rects = np.concatenate((rects, np.zeros_like(rects)))
                                    queue = np.concatenate((queue, np.zeros_like(queue)))
                                    done = np.concatenate((done, np.zeros_like(done)))
                                rects[n_reg, 0], rects[n_reg, 1] = a0, a1
                                rects[n_reg, 2], rects[n_reg, 3] = b0, b1
                                owner[a0:a1 + 1, b0:b1 + 1] = n_reg + 1
                                n_reg += 1
                                queue[tail] = n_reg
                                tail += 1
                                again = True
                        s = e + 1
            # one gateway per touching region that has not walked its border yet
            for side in range(4):
                n = _side_length(q0, q1, p0, p1, side, h, w)
                s = 0
                while s < n:
                    lab, e = _run_end(owner, q0, q1, p0, p1, side, s, n)
                    if lab > 0 and not done[lab - 1]:
                        out_r, out_c, in_r, in_c = _side_pixel(q0, q1, p0, p1, side,
                                                               s + (e - s) // 2)
                        if n_gate == len(gates):
                            gates = np.concatenate((gates, np.zeros_like(gates)))
                        gates[n_gate, 0], gates[n_gate, 1] = k - 1, lab - 1
                        gates[n_gate, 2], gates[n_gate, 3] = in_r, in_c
                        gates[n_gate, 4], gates[n_gate, 5] = out_r, out_c
                        n_gate += 1
                    s = e + 1
            done[k - 1] = True
    for i in range(h):
        for j in range(w):
            owner[i, j] = owner[i, j] - 1 if owner[i, j] > 0 else -1
    return owner, rects[:n_reg].copy(), gates[:n_gate].copy()


# ---------------------------------------------------------------------- clusters
@njit(cache=True)
def _clip_band(pr, pc, qr, qc, lo, hi, span):
    """Widen ``span`` ``[min col, max col]`` by the part of segment p -> q (raster row, col)
    with ``lo <= row <= hi``."""
    if pr == qr:
        if lo <= pr <= hi:
            span[0] = min(span[0], min(pc, qc))
            span[1] = max(span[1], max(pc, qc))
        return
    t0 = (lo - pr) / (qr - pr)
    t1 = (hi - pr) / (qr - pr)
    if t0 > t1:
        t0, t1 = t1, t0
    t0 = max(t0, 0.0)
    t1 = min(t1, 1.0)
    if t0 > t1:
        return
    a = pc + t0 * (qc - pc)
    b = pc + t1 * (qc - pc)
    span[0] = min(span[0], min(a, b))
    span[1] = max(span[1], max(a, b))


@njit(cache=True)
def hull_free(blocked_cum, hr, hc, r0, r1, c0, c1):
    """Whether every point of the convex hull of the hub ``(hr, hc)`` (continuous raster
    coordinates) and the pixel centres of rectangle ``(r0, r1, c0, c1)`` keeps the clearances,
    judged on the free pixels (:mod:`planners.cspace`): every point of a 2 x 2 block of free
    pixels, and of a segment between two neighbouring free pixels' centres, keeps them.

    A point ``x`` off the pixel-centre lines lies in the block of pixels
    ``floor(x - 0.5) + {0, 1}`` per axis; on a line it needs only the pixels of that line. So
    pixel ``(i, j)`` is needed exactly when the hull meets the open square
    ``(i - 0.5, i + 1.5) x (j - 0.5, j + 1.5)``; each row band's column span is that of the
    hull's edges clipped to the band.

    Args:
        blocked_cum: ``(H, W + 1)`` int32 running count of blocked pixels along each row.
    """
    tol = 1e-7  # pixels: the open squares, with room for rounding
    h = blocked_cum.shape[0]
    w = blocked_cum.shape[1] - 1
    pr = np.array([hr, r0 + 0.5, r0 + 0.5, r1 + 0.5, r1 + 0.5])
    pc = np.array([hc, c0 + 0.5, c1 + 0.5, c0 + 0.5, c1 + 0.5])
    ia = np.array([0, 0, 0, 0, 1, 1, 2, 3])  # hub to each corner, then the rectangle's sides
    ib = np.array([1, 2, 3, 4, 2, 3, 4, 4])
    i_lo = math.floor(min(hr, r0 + 0.5) - 1.5 + tol) + 1
    i_hi = math.ceil(max(hr, r1 + 0.5) + 0.5 - tol) - 1
    if i_lo < 0 or i_hi >= h:
        return False
    span = np.empty(2)
    for i in range(i_lo, i_hi + 1):
        span[0] = np.inf
        span[1] = -np.inf
        for e in range(8):
            _clip_band(pr[ia[e]], pc[ia[e]], pr[ib[e]], pc[ib[e]], i - 0.5 + tol, i + 1.5 - tol,
                       span)
        if span[0] > span[1]:
            continue
        j0 = math.floor(span[0] - 1.5 + tol) + 1
        j1 = math.ceil(span[1] + 0.5 - tol) - 1
        if j0 < 0 or j1 >= w:
            return False
        if blocked_cum[i, j1 + 1] - blocked_cum[i, j0] > 0:
            return False
    return True


@njit(cache=True)
def cluster(blocked_cum, rects, hubs, order, adj_ptr, adj_idx):
    """Group touching regions into star-shaped clusters, each around the hub of its seed.

    Regions are taken as seeds in ``order``; a seed's cluster grows depth-first over touching
    regions not yet in a cluster whose hull with the hub is free (:func:`hull_free`): the hub
    sees every pixel centre of its cluster.

    Args:
        blocked_cum: ``(H, W + 1)`` running count of blocked pixels along each row.
        rects: ``(R, 4)`` inclusive ``(r0, r1, c0, c1)``.
        hubs: ``(R, 2)`` continuous raster point of each region (its hub if it is a seed).
        order: ``(R,)`` the seed order.
        adj_ptr, adj_idx: CSR lists of touching regions.

    Returns:
        ``(cluster, seeds)``: ``(R,)`` cluster of each region; ``(K,)`` the seed of each.
    """
    n = rects.shape[0]
    clu = np.full(n, -1, np.int64)
    seeds = np.empty(n, np.int64)
    stack = np.empty(n, np.int64)
    k = 0
    for t in range(n):
        s = order[t]
        if clu[s] >= 0:
            continue
        clu[s] = k
        seeds[k] = s
        hr, hc = hubs[s, 0], hubs[s, 1]
        stack[0] = s
        top = 1
        while top > 0:
            top -= 1
            u = stack[top]
            for p in range(adj_ptr[u], adj_ptr[u + 1]):
                v = adj_idx[p]
                if clu[v] < 0 and hull_free(blocked_cum, hr, hc, rects[v, 0], rects[v, 1],
                                            rects[v, 2], rects[v, 3]):
                    clu[v] = k
                    stack[top] = v
                    top += 1
        k += 1
    return clu, seeds[:k].copy()


@njit(cache=True)
def keep_apart(first, members, sees_ptr, sees_idx):
    """Greedy thinning of gateways: within each group (``members[first[g]:first[g + 1]]``,
    in order) a gateway is kept unless it sees one kept before it.

    Args:
        first: ``(n_groups + 1,)`` offsets into ``members``.
        members: gateway ids grouped.
        sees_ptr, sees_idx: CSR lists, per gateway id, of the gateways of its group it sees.

    Returns:
        ``(n_gateways,)`` bool: kept.
    """
    keep = np.zeros(len(sees_ptr) - 1, np.bool_)
    for g in range(len(first) - 1):
        for t in range(first[g], first[g + 1]):
            u = members[t]
            ok = True
            for p in range(sees_ptr[u], sees_ptr[u + 1]):
                if keep[sees_idx[p]]:
                    ok = False
                    break
            keep[u] = ok
    return keep
