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

import heapq
import math

import numpy as np

from planners.cspace import CSpace
from planners.graph import NoPath, WaypointGraph

_SQRT2 = math.sqrt(2.0)
_MOVES = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
          (-1, -1, _SQRT2), (-1, 1, _SQRT2), (1, -1, _SQRT2), (1, 1, _SQRT2)]


def octile(dr, dc):
    """Octile distance for grid offsets (arrays or scalars), in cells."""
    dr, dc = np.abs(dr), np.abs(dc)
    return np.maximum(dr, dc) + (_SQRT2 - 1.0) * np.minimum(dr, dc)


def astar_grid(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
               ) -> tuple[np.ndarray, float]:
    """Shortest 8-connected path on a boolean grid (no corner cutting).

    Args:
        free: ``(H, W)`` bool, True where a cell may be entered.
        start: ``(row, col)`` start cell.
        goal: ``(row, col)`` goal cell.

    Returns:
        ``(path, cost)``: ``(K, 2)`` int cells start -> goal, and its length in cells.

    Raises:
        ValueError: start or goal off the grid or not free.
        NoPath: the goal cannot be reached.
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    for what, (r, c) in (("start", start), ("goal", goal)):
        if not (0 <= r < h and 0 <= c < w):
            raise ValueError(f"{what} {(r, c)} is outside the {free.shape} grid")
        if not free[r, c]:
            raise ValueError(f"{what} {(r, c)} is not a free cell")
    start, goal = (int(start[0]), int(start[1])), (int(goal[0]), int(goal[1]))
    g_cost = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(float(octile(start[0] - goal[0], start[1] - goal[1])), 0.0, start)]
    closed: set[tuple[int, int]] = set()
    while heap:
        _, g, cur = heapq.heappop(heap)
        if cur in closed:
            continue
        if cur == goal:
            path = [cur]
            while path[-1] in parent:
                path.append(parent[path[-1]])
            return np.array(path[::-1], dtype=int), g
        closed.add(cur)
        r, c = cur
        for dr, dc, step in _MOVES:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < h and 0 <= nc < w) or not free[nr, nc]:
                continue
            if dr and dc and not (free[r, nc] and free[nr, c]):
                continue
            ng = g + step
            if ng < g_cost.get((nr, nc), math.inf):
                g_cost[(nr, nc)] = ng
                parent[(nr, nc)] = cur
                hh = float(octile(nr - goal[0], nc - goal[1]))
                heapq.heappush(heap, (ng + hh, ng, (nr, nc)))
    raise NoPath(f"no path from {start} to {goal} on the grid")


def astar_search(adj, nodes: np.ndarray, si, sd, gi, gd) -> list[int] | None:
    """A* over a grid graph between sets of attachment nodes.

    The start is a virtual node joined to nodes ``si`` at costs ``sd``; the goal one joined to
    ``gi`` at ``gd``. The heuristic of node ``n`` is ``min_j octile(n, gi[j]) + gd[j]``:
    admissible because grid moves cost at least the octile distance.

    Args:
        adj: ``(N, N)`` scipy CSR adjacency with edge lengths, metres.
        nodes: ``(N, 2)`` world coordinates, metres.
        si, sd: start attachment node ids and distances.
        gi, gd: goal attachment node ids and distances.

    Returns:
        The node ids from a start attachment to a goal attachment, or None when unreachable.
    """
    indptr, indices, data = adj.indptr, adj.indices, adj.data
    goal_pts = nodes[np.asarray(gi)]
    goal_extra = np.asarray(gd, dtype=float)
    goal_cost = dict(zip(np.asarray(gi).tolist(), goal_extra.tolist(), strict=True))

    def heuristic(n: int) -> float:
        d = nodes[n] - goal_pts
        return float(np.min(octile(d[:, 0], d[:, 1]) + goal_extra))

    g_cost: dict[int, float] = {}
    parent: dict[int, int] = {}
    heap = []
    for n, d in zip(np.asarray(si).tolist(), np.asarray(sd).tolist(), strict=True):
        if d < g_cost.get(n, math.inf):
            g_cost[n] = d
            heapq.heappush(heap, (d + heuristic(n), d, n, -1))
    closed: set[int] = set()
    best, best_end = math.inf, None
    while heap:
        f, g, n, _ = heapq.heappop(heap)
        if f >= best:
            break
        if n in closed:
            continue
        closed.add(n)
        if n in goal_cost and g + goal_cost[n] < best:
            best, best_end = g + goal_cost[n], n
        for k in range(indptr[n], indptr[n + 1]):
            m = int(indices[k])
            ng = g + float(data[k])
            if m not in closed and ng < g_cost.get(m, math.inf):
                g_cost[m] = ng
                parent[m] = n
                heapq.heappush(heap, (ng + heuristic(m), ng, m, n))
    if best_end is None:
        return None
    ids = [best_end]
    while ids[-1] in parent:
        ids.append(parent[ids[-1]])
    return ids[::-1]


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
