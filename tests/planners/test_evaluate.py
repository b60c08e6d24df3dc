import numpy as np
import pytest

import planners
from maze import Maze
from planners.cspace import CSpace
from planners.evaluate import Reference, sample_pairs


def test_reference_is_straight_in_an_open_box_and_longer_around_a_wall():
    cs = CSpace(Maze.named("open"))
    ref = Reference(cs)
    a, b = np.array([[-0.1, -0.1]]), np.array([[0.1, 0.1]])
    assert ref.lengths(a, b)[0] == pytest.approx(np.hypot(0.2, 0.2))
    m = Maze.from_ascii("#######\n#.....#\n#.....#\n#.###.#\n#.....#\n#######\n")
    cs = CSpace(m)
    s, g = m.cell_to_world((4, 3)), m.cell_to_world((2, 3))
    length = Reference(cs).lengths(s[None], g[None])[0]
    # around the block: longer than straight, shorter than the Manhattan detour via the side
    assert 2 * m.cell_size < length < 2 * m.cell_size + 2 * 2 * m.cell_size


def test_pairs_share_a_component(two_rooms):
    cs = CSpace(two_rooms)
    s, g = sample_pairs(cs, 100, np.random.default_rng(0))
    assert (cs.component(s) == cs.component(g)).all()
    assert len(set(cs.component(s).tolist())) == 2


def test_evaluate_metrics():
    m = Maze.named("classic")
    g = planners.build("convex", m)
    r = planners.evaluate(g, m, n_pairs=20, seed=0)
    assert r["pair_success"] == 1.0 and r["edge_validity"] == 1.0 and r["coverage"] == 1.0
    assert 0.98 <= r["path_ratio_shortcut"] <= r["path_ratio"] + 1e-9
    assert r["nodes"] == len(g.nodes) and "foveal_steps" not in r
    cur = planners.evaluate(planners.build("curiosity", m), m, n_pairs=3)
    assert cur["foveal_steps"] > 0
    sparse = planners.evaluate(planners.build("prm", m, samples=20), m, n_pairs=20)
    assert sparse["pair_success"] < 1.0  # too few samples to join every pair
    with pytest.raises(ValueError, match="another layout"):
        planners.evaluate(g, Maze.named("open"))
