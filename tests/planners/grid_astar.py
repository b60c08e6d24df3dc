"""Reference A* on a boolean cell grid, for the tests: an independent check of the planners'
shortest paths on hand-made grids (the library searches graphs with planners.search)."""

from __future__ import annotations

import heapq
import math

import numpy as np

from planners import NoPath
from planners.search import octile

_SQRT2 = math.sqrt(2.0)
_MOVES = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
          (-1, -1, _SQRT2), (-1, 1, _SQRT2), (1, -1, _SQRT2), (1, 1, _SQRT2)]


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
