"""Quadtree baseline (reference, section 2.7.3).

The C-space raster, padded to a power of two, is split into four equal squares until every leaf
is all free or all blocked. Free leaves are nodes (their centres), and leaves sharing a stretch of
border are joined: the segment between the centres of two edge-adjacent squares of a quadtree
stays inside the two squares, so every edge keeps line of sight.
"""

from __future__ import annotations

import numpy as np

from planners.cspace import CSpace
from planners.graph import WaypointGraph


def build_quadtree(cspace: CSpace, rng: np.random.Generator, min_size: float = 0.0
                   ) -> WaypointGraph:
    """Free quadtree leaves (down to ``min_size`` metres, at least one pixel; smaller mixed
    squares count blocked)."""
    del rng  # deterministic
    min_px = max(1, int(2 ** np.floor(np.log2(max(min_size / cspace.res, 1.0)))))
    hp, wp = cspace.shape
    size = 1 << int(np.ceil(np.log2(max(hp, wp))))
    free = np.zeros((size, size), dtype=bool)
    free[:hp, :wp] = cspace.free_px
    leaf_id = -np.ones((size, size), dtype=np.int64)
    centres, sizes = [], []
    covered = np.zeros((size, size), dtype=bool)  # pixels already inside a leaf
    s = size
    while s >= max(int(min_px), 1):
        n = size // s
        blocks = free.reshape(n, s, n, s)
        all_free = blocks.all(axis=(1, 3))
        done = covered.reshape(n, s, n, s).any(axis=(1, 3))
        mixed_any = blocks.any(axis=(1, 3))
        # A leaf: an all-free block not inside a bigger leaf; all-blocked blocks just stop.
        leaf = all_free & ~done
        bi, bj = np.nonzero(leaf)
        base = len(centres)
        centres.extend(np.stack([bi * s + s / 2.0, bj * s + s / 2.0], axis=1).tolist())
        sizes.extend([s] * len(bi))
        ids = np.full((n, n), -1, dtype=np.int64)
        ids[bi, bj] = base + np.arange(len(bi))
        big = np.kron(ids, np.ones((s, s), dtype=np.int64)) if s > 1 else ids
        newly = big >= 0
        leaf_id[newly] = big[newly]
        covered |= newly | np.kron(~mixed_any, np.ones((s, s), dtype=bool))
        s //= 2
    leaf_id = leaf_id[:hp, :wp]
    pairs = []
    for a, b in ((leaf_id[:, :-1], leaf_id[:, 1:]), (leaf_id[:-1, :], leaf_id[1:, :])):
        sel = (a >= 0) & (b >= 0) & (a != b)
        pairs.append(np.stack([a[sel], b[sel]], axis=1))
    edges = np.unique(np.sort(np.vstack(pairs), axis=1), axis=0)
    nodes = cspace.to_world(np.array(centres).reshape(-1, 2))
    return WaypointGraph(cspace, nodes, edges, ["cell"] * len(nodes), "quadtree",
                         stats={"leaves": len(nodes), "max_leaf_px": int(max(sizes, default=0))})
