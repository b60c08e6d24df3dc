"""Compiled loops of the rectangle decomposition (algorithm 2), with numba.

Growing a rectangle and walking its border are short sequential loops, run once per region: in
numpy each region cost about 0.85 ms of interpreter overhead (1.3 s for the 1 565 regions of a
real-size board at 0.31 mm pixels); compiled they cost microseconds. The loops follow
:mod:`planners.regions` step for step; only the bookkeeping is here.
"""

from __future__ import annotations

import numpy as np
from numba import njit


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
def _side(rect, side, h, w):
    """Pixels just outside side ``side`` of rectangle ``rect`` (in order), with the pixel of
    the rectangle beside each: arrays (out_r, out_c, in_r, in_c)."""
    r0, r1, c0, c1 = rect[0], rect[1], rect[2], rect[3]
    if side < 2:
        row = r0 - 1 if side == 0 else r1 + 1
        inr = r0 if side == 0 else r1
        n = c1 - c0 + 1 if 0 <= row < h else 0
        out_r = np.full(n, row, np.int64)
        out_c = np.arange(c0, c0 + n).astype(np.int64)
        return out_r, out_c, np.full(n, inr, np.int64), out_c.copy()
    col = c0 - 1 if side == 2 else c1 + 1
    inc = c0 if side == 2 else c1
    n = r1 - r0 + 1 if 0 <= col < w else 0
    out_r = np.arange(r0, r0 + n).astype(np.int64)
    out_c = np.full(n, col, np.int64)
    return out_r, out_c, out_r.copy(), np.full(n, inc, np.int64)


@njit(cache=True)
def decompose(free, rand):
    """Algorithm 2 over a free-pixel raster.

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
    owner = np.where(free, 0, -1).astype(np.int32)
    cap = 1024
    rects = np.zeros((cap, 4), np.int64)
    gcap = 4096
    gates = np.zeros((gcap, 6), np.int64)
    n_reg = 0
    n_gate = 0
    queue = np.zeros(cap, np.int64)
    marks = dict()  # (pair code, pixel) of gateways made, so the other side makes none
    first = True
    scan = 0  # every pixel before this row-major index is claimed or blocked
    while True:
        seed_r = seed_c = -1
        if first:  # the first seed is drawn at random among the free pixels
            count = 0
            for i in range(h):
                for j in range(w):
                    if owner[i, j] == 0:
                        count += 1
            u = int(rand * count)
            for i in range(h):
                for j in range(w):
                    if owner[i, j] == 0:
                        if u == 0 and seed_r < 0:
                            seed_r, seed_c = i, j
                        u -= 1
            first = False
        else:  # other components: the first unclaimed pixel, row-major
            while scan < h * w and owner[scan // w, scan % w] != 0:
                scan += 1
            if scan < h * w:
                seed_r, seed_c = scan // w, scan % w
        if seed_r < 0:
            break
        # one region from the seed, then breadth-first from every new region's gateways
        r0, r1, c0, c1 = _grow(owner, seed_r, seed_c)
        if n_reg == len(rects):
            rects = np.concatenate((rects, np.zeros_like(rects)))
            queue = np.concatenate((queue, np.zeros_like(queue)))
        rects[n_reg, 0], rects[n_reg, 1], rects[n_reg, 2], rects[n_reg, 3] = r0, r1, c0, c1
        owner[r0:r1 + 1, c0:c1 + 1] = n_reg + 1
        n_reg += 1
        head = n_reg - 1
        tail = n_reg
        queue[head] = n_reg  # region ids in the queue are 1-based
        while head < tail:
            k = queue[head]
            head += 1
            rect = rects[k - 1]
            # seed new regions from runs of unclaimed pixels until none is left
            again = True
            while again:
                again = False
                for side in range(4):
                    out_r, out_c, _, _ = _side(rect, side, h, w)
                    n = len(out_r)
                    s = 0
                    while s < n:
                        lab = owner[out_r[s], out_c[s]]
                        e = s
                        while e + 1 < n and owner[out_r[e + 1], out_c[e + 1]] == lab:
                            e += 1
                        if lab == 0:
                            m = s + (e - s) // 2
                            if owner[out_r[m], out_c[m]] == 0:
                                a0, a1, b0, b1 = _grow(owner, out_r[m], out_c[m])
                                if n_reg == len(rects):
                                    rects = np.concatenate((rects, np.zeros_like(rects)))
                                    queue = np.concatenate((queue, np.zeros_like(queue)))
                                    rect = rects[k - 1]
                                rects[n_reg, 0], rects[n_reg, 1] = a0, a1
                                rects[n_reg, 2], rects[n_reg, 3] = b0, b1
                                owner[a0:a1 + 1, b0:b1 + 1] = n_reg + 1
                                n_reg += 1
                                queue[tail] = n_reg
                                tail += 1
                                again = True
                        s = e + 1
            # one gateway per run into another region (unless made from the other side)
            for side in range(4):
                out_r, out_c, in_r, in_c = _side(rect, side, h, w)
                n = len(out_r)
                s = 0
                while s < n:
                    lab = owner[out_r[s], out_c[s]]
                    e = s
                    while e + 1 < n and owner[out_r[e + 1], out_c[e + 1]] == lab:
                        e += 1
                    if lab > 0:
                        lo, hi = min(k, lab), max(k, lab)
                        code = lo * 2_000_000_000 + hi
                        seen = False
                        for t in range(s, e + 1):
                            if (code, out_r[t] * w + out_c[t]) in marks:
                                seen = True
                                break
                        if not seen:
                            m = s + (e - s) // 2
                            if n_gate == len(gates):
                                gates = np.concatenate((gates, np.zeros_like(gates)))
                            gates[n_gate, 0], gates[n_gate, 1] = k - 1, lab - 1
                            gates[n_gate, 2], gates[n_gate, 3] = in_r[m], in_c[m]
                            gates[n_gate, 4], gates[n_gate, 5] = out_r[m], out_c[m]
                            n_gate += 1
                            marks[(code, in_r[m] * w + in_c[m])] = True
                            marks[(code, out_r[m] * w + out_c[m])] = True
                    s = e + 1
    for i in range(h):
        for j in range(w):
            owner[i, j] = owner[i, j] - 1 if owner[i, j] > 0 else -1
    return owner, rects[:n_reg].copy(), gates[:n_gate].copy()
