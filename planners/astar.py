"""A* on the C-space raster: the baseline that uses every free pixel as a node.

Reference, section 2.7.1: the map is a grid, and the grid is a graph A* can search directly; the
cost is that every bit of the map takes part in the search. The grid is the working raster of the
C-space (its pixel follows the clearances and the layout, see :mod:`planners.cspace`), not the
layout's cells: a cell of 1 mm cannot hold the ball and one of 5 cm wastes a corridor. Moves go
to the 8 neighbours; a diagonal move needs both pixels it squeezes between to be free (no corner
cutting). The heuristic is the octile distance, exact on an empty 8-connected grid and never
above the true cost.
"""

from __future__ import annotations

import numpy as np

from planners.cspace import CSpace
from planners.graph import WaypointGraph
from planners.search import astar_search, octile

__all__ = ["astar_search", "build_astar", "octile"]


def build_astar(cspace: CSpace, rng: np.random.Generator, spacing: float | None = None
                ) -> WaypointGraph:
    """Every free pixel of the working raster (or of a sub-lattice ``spacing`` metres apart) is
    a node, 8-connected; a diagonal move needs both pixels it squeezes between to be free.

    Args:
        spacing: lattice pitch, metres; None for the raster's own pixel (then every edge joins
            8-neighbouring free pixels and keeps the clearances by construction, and narrow
            passages stay open; a coarser lattice's edges are checked with the exact engine).
    """
    del rng  # deterministic
    stride = 1 if spacing is None else max(1, int(round(float(spacing) / cspace.res)))
    free = cspace.free_px[::stride, ::stride]
    cells = np.argwhere(free)
    index = -np.ones(free.shape, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    edges = []
    h, w = free.shape
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # each undirected move once
        a = cells
        b = cells + (dr, dc)
        inside = (b[:, 0] >= 0) & (b[:, 0] < h) & (b[:, 1] >= 0) & (b[:, 1] < w)
        a, b = a[inside], b[inside]
        good = free[b[:, 0], b[:, 1]]
        if dr and dc:
            good &= free[a[:, 0], b[:, 1]] & free[b[:, 0], a[:, 1]]
        edges.append(np.stack([index[a[good, 0], a[good, 1]], index[b[good, 0], b[good, 1]]], 1))
    edges = np.concatenate(edges) if edges else np.zeros((0, 2), dtype=int)
    nodes = cspace.px_centre(cells * stride)
    # A* (octile heuristic, Python) up to 30 000 nodes; above, scipy's compiled Dijkstra finds
    # the same shortest path faster than interpreted A* does.
    search = "astar" if len(nodes) <= 30_000 else "dijkstra"
    return WaypointGraph(cspace, nodes, edges, ["cell"] * len(nodes), "astar",
                         stats={"cells": int(len(nodes)), "stride_px": stride,
                                "edges_checked": stride == 1, "search": search},
                         search=search)
