import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planners import NoPath
from tests.planners.grid_astar import astar_grid

S2 = math.sqrt(2.0)


def grid(text: str) -> np.ndarray:
    return np.array([[ch == "." for ch in row] for row in text.split()])


def test_empty_grid_diagonal():
    _, cost = astar_grid(np.ones((5, 5), bool), (0, 0), (4, 4))
    assert cost == pytest.approx(4 * S2)


def test_wall_forces_detour():
    g = grid("""
    .....
    .###.
    .#...
    .#.#.
    ...#.
    """)
    path, cost = astar_grid(g, (2, 2), (4, 0))
    # down, down, left, left: the diagonal (3,2) -> (4,1) would cut the corner of wall (3,1)
    assert cost == pytest.approx(4.0)
    assert path[0].tolist() == [2, 2] and path[-1].tolist() == [4, 0]


def test_no_corner_cutting():
    g = grid("""
    .#
    #.
    """)
    with pytest.raises(NoPath):
        astar_grid(g, (0, 0), (1, 1))


def test_bad_endpoints():
    g = grid("..\n.#")
    with pytest.raises(ValueError, match="goal"):
        astar_grid(g, (0, 0), (1, 1))
    with pytest.raises(ValueError, match="start"):
        astar_grid(g, (5, 0), (0, 1))


def _dijkstra_cost(free, s, t):
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for r in range(h):
            for c in range(w):
                nr, nc = r + dr, c + dc
                if not (0 <= nr < h and 0 <= nc < w) or not (free[r, c] and free[nr, nc]):
                    continue
                if dr and dc and not (free[r, nc] and free[nr, c]):
                    continue
                rows.append(idx[r, c])
                cols.append(idx[nr, nc])
                wts.append(S2 if dr and dc else 1.0)
    m = coo_matrix((wts, (rows, cols)), shape=(h * w, h * w))
    return dijkstra(m, directed=False, indices=idx[s])[idx[t]]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_optimal_against_dijkstra(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((8, 9)) > 0.3
    cells = np.argwhere(free)
    s, t = (tuple(cells[i]) for i in rng.integers(len(cells), size=2))
    best = _dijkstra_cost(free, s, t)
    if np.isinf(best):
        with pytest.raises(NoPath):
            astar_grid(free, s, t)
        return
    path, cost = astar_grid(free, s, t)
    assert cost == pytest.approx(best)
    steps = np.abs(np.diff(path, axis=0))
    assert (steps <= 1).all() and free[path[:, 0], path[:, 1]].all()
