"""A* on the cell grid: the baseline that uses every free cell as a node.

Reference, section 2.7.1: the map is a grid, and the grid is a graph A* can search directly; the
cost is that every bit of the map takes part in the search. Moves go to the 8 neighbours; a
diagonal move needs both cells it squeezes between to be free (no corner cutting), so every move
keeps the ball centre half a cell (10 mm) from the walls. The heuristic is the octile distance,
exact on an empty 8-connected grid and never above the true cost.
"""

from __future__ import annotations

import numpy as np

from planners.cspace import CSpace
from planners.graph import WaypointGraph
from planners.search import astar_search, octile

__all__ = ["astar_search", "build_astar", "octile"]


def build_astar(cspace: CSpace, rng: np.random.Generator) -> WaypointGraph:
    """Every free maze cell whose centre is free in the C-space becomes a node; 8-connected."""
    del rng  # deterministic
    m = cspace.maze
    cells = m.free_cells()
    centres = m.cell_to_world(cells)
    cells = cells[cspace.is_free(centres)]
    index = -np.ones(m.shape, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    ok = np.zeros(m.shape, dtype=bool)
    ok[cells[:, 0], cells[:, 1]] = True
    edges = []
    h, w = m.shape
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # each undirected move once
        a = cells
        b = cells + (dr, dc)
        inside = (b[:, 0] >= 0) & (b[:, 0] < h) & (b[:, 1] >= 0) & (b[:, 1] < w)
        a, b = a[inside], b[inside]
        good = ok[b[:, 0], b[:, 1]]
        if dr and dc:
            good &= ok[a[:, 0], b[:, 1]] & ok[b[:, 0], a[:, 1]]
        edges.append(np.stack([index[a[good, 0], a[good, 1]], index[b[good, 0], b[good, 1]]], 1))
    edges = np.concatenate(edges) if edges else np.zeros((0, 2), dtype=int)
    nodes = m.cell_to_world(cells)
    return WaypointGraph(cspace, nodes, edges, ["cell"] * len(nodes), "astar",
                         stats={"cells": int(len(nodes))}, search="astar")
