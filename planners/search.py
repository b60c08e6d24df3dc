"""A* over a weighted grid graph between sets of attachment points (the search of grid graphs).

:class:`planners.graph.WaypointGraph` searches graphs built on a grid (``search="astar"``) with
:func:`astar_search`; the octile distance is its admissible heuristic.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

_SQRT2 = math.sqrt(2.0)

__all__ = ["astar_search", "octile"]


def octile(dr, dc):
    """Octile distance for grid offsets (arrays or scalars), in cells."""
    dr, dc = np.abs(dr), np.abs(dc)
    return np.maximum(dr, dc) + (_SQRT2 - 1.0) * np.minimum(dr, dc)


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
