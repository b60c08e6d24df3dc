"""Geodesic distances (maze/geodesic.py) and the dense reward built on them."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from maze import Maze
from maze.env import CONTACT_SLACK
from maze.geodesic import Geodesic

# A hand-made grid: 2 cm cells, a wall of one cell's width rising from the bottom (rows 3-5 of
# column 4), so the way from the left to the right goes over its top.
WALL = """\
cell_size: 0.02
#########
#.......#
#.......#
#...#...#
#...#...#
#...#...#
#########
"""
CELL = 0.02


def _over_the_wall(a, b, x0, x1, top, c) -> float:
    """The shortest way from ``a`` (left of the wall, below its top) to ``b`` (right): a tangent
    to the rounded top-left corner (radius ``c`` about ``(x0, top)``), its arc up to the top,
    the top, then the same on the right, mirrored."""
    total = x1 - x0
    for p, corner, mirror in ((a, (x0, top), 1.0), (b, (x1, top), -1.0)):
        d = np.asarray(p, dtype=float) - np.asarray(corner)
        d[0] *= mirror  # the right side seen in a mirror: the same construction
        dist = math.hypot(*d)
        side = math.atan2(d[1], d[0]) % (2 * math.pi)  # in (pi/2, 3 pi/2): left of the corner
        contact = side - math.acos(c / dist)  # where the tangent from p touches the arc
        total += math.sqrt(dist * dist - c * c) + c * (contact - math.pi / 2)
    return total


def test_geodesic_goes_round_a_wall_exactly():
    m = Maze.from_ascii(WALL)
    c = 0.00635 - CONTACT_SLACK
    geo = Geodesic(m.geometry, c, 0.0)
    wall = [w for w in m.geometry.walls if w[2] - w[0] < 0.03 and w[3] - w[1] < 0.07]
    (x0, y0, x1, top), = wall  # the inner wall (the frame's boxes are the others)
    a = np.array([x0 - 0.02, y0 + 0.01])
    b = np.array([x1 + 0.03, y0 + 0.015])
    want = _over_the_wall(a, b, x0, x1, top, c)
    got = geo.distance(a, b)
    # upper bound of the true way, within the chords' excess on the two quarter arcs
    assert want - 1e-9 <= got <= want + 2 * 4 * geo.step_error + 1e-9
    assert got > 1.5 * np.linalg.norm(a - b)  # geodesic, not the straight line
    # in sight: exactly the straight line
    assert geo.distance(a, a + [0.0, 0.02]) == pytest.approx(0.02, abs=1e-12)


def test_geodesic_agrees_with_the_full_visibility_graph_on_a_board():
    """The reduced graph (supporting lines only, taut turns) gives the distances of the full
    visibility graph over the same vertices and the query points."""
    from scipy.sparse.csgraph import shortest_path

    m = Maze.named("classic")
    g = m.geometry
    geo = Geodesic(g, 0.00635, 0.0)
    pts = g.sample_fits(np.random.default_rng(1), 16, 0.0064, 0.0)
    every = np.vstack([geo.nodes, pts])
    n = len(every)
    i, j = np.triu_indices(n, 1)
    seen = g.segment_clear(every[i], every[j], geo.clearance, 0.0)
    full = np.zeros((n, n))
    full[i[seen], j[seen]] = np.linalg.norm(every[i[seen]] - every[j[seen]], axis=1)
    want = shortest_path(full, method="D", directed=False)[-16:, -16:]
    a, b = np.triu_indices(16, 1)
    got = geo.distance(pts[a], pts[b])
    assert np.allclose(got, want[a, b], atol=1e-9)
    field = geo.to_goal(pts[0])  # one goal, one point at a time: the same
    assert np.allclose([field(p) for p in pts], want[0], atol=1e-9)


def test_dense_reward_batched_equals_scalar_and_the_step():
    env = gym.make("LabyrinthDense-v0", maze="classic")
    try:
        base = env.unwrapped
        obs, _ = env.reset(seed=0)
        rng = np.random.default_rng(0)
        rewards, achieved = [], []
        for _ in range(30):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
            rewards.append(r)
            achieved.append(obs["achieved_goal"])
            assert r == pytest.approx(base.compute_reward(obs["achieved_goal"],
                                                          obs["desired_goal"], info), abs=1e-6)
        geo = base.geodesic
        pts = base.maze.geometry.sample_fits(rng, 40, geo.clearance + 1e-4, 0.0)
        a, g = pts[:20].astype(np.float32), pts[20:].astype(np.float32)
        batch = base.compute_reward(a, g, np.array([{}] * 20))
        single = [base.compute_reward(a[k], g[k], {}) for k in range(20)]
        assert batch.shape == (20,) and np.allclose(batch, single, atol=1e-12)
        assert np.all(batch <= -np.linalg.norm(a - g, axis=1) + 1e-6)  # never under the line
        assert np.any(batch < -1.2 * np.linalg.norm(a - g, axis=1))  # walls in the way count
    finally:
        env.close()


def test_dense_reward_options_are_checked():
    with pytest.raises(ValueError, match="reward_type"):
        gym.make("Labyrinth-v0", maze="classic", reward_type="shaped")
    with pytest.raises(ValueError, match="position goals"):
        gym.make("Labyrinth-v0", maze="classic", reward_type="dense", goal_velocity=True)
