"""Hops drawn along a plan (maze.path_hops, LabyrinthLocalEnv(hop_path=...)) on a hard board."""

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
import planners
from maze.constants import STEEL_BALL_RADIUS
from maze.generate import hard_board
from maze.layout import LayoutError
from maze.wrappers import ChainedHops
from planners.profile import speed_profile


@pytest.fixture(scope="module")
def course():
    """A hard board (seed 2100, never in the suite), its course plan and speed profile."""
    m = hard_board(seed=2100, size=(0.276, 0.231))
    wall, hole = m.clearances(STEEL_BALL_RADIUS)
    path = planners.build("course", m, clearance=wall, hole_clearance=hole,
                          seed=0).plan(m.start_xy, m.goal_xy)
    return m, np.asarray(path), speed_profile(path, 1.5, 0.5).v


def local(m, path, speed, **kw):
    return gym.make("LabyrinthLocal-v0", maze=m, goal_velocity=True, min_goal_dist=0.015,
                    max_goal_dist=0.1, hop_path=path, hop_path_speed=speed, **kw).unwrapped


def gap_to(path, p):
    a, b = path[:-1], path[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * d - p).T)))


def test_hops_start_on_the_plan_and_go_ahead_along_it_in_clear_sight(course):
    m, path, speed = course
    env = local(m, path, speed)
    hops = env.hop_path
    moving = 0
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        start, goal = obs["achieved_goal"][:2].astype(float), obs["desired_goal"].astype(float)
        s_start = hops.where
        assert gap_to(path, start) < 1e-6
        assert gap_to(path, goal[:2]) < 1e-6
        s_goal = hops.locate(goal[:2])
        assert 0.015 - 1e-6 <= s_goal - s_start <= 0.1 + 1e-6
        assert m.geometry.segment_clear(start, goal[:2], STEEL_BALL_RADIUS,
                                        0.5 * m.clearances(STEEL_BALL_RADIUS)[1])
        v = goal[2:]
        if np.hypot(*v) > 0:
            moving += 1
            _, direction = hops.at(s_goal)
            assert np.hypot(*v) <= hops.speed_at(s_goal) + 1e-6
            assert float(v @ direction[0]) == pytest.approx(np.hypot(*v), rel=1e-5)
    assert 2 <= moving <= 10  # about half are passed at speed (moving_goal_share 0.5)


def test_a_chained_hop_goes_on_along_the_plan_from_the_ball(course):
    m, path, speed = course
    env = local(m, path, speed)
    chain = ChainedHops(env, 3, 150)
    chain.reset(seed=3)
    first = env.hop_path.where
    goal, vel = env.draw_hop(env.hop_path.at(first + 0.03)[0][0])
    assert env.hop_path.locate(goal) > first + 0.03 + 0.01
    assert gap_to(path, goal) < 1e-6


def test_the_same_seed_draws_the_same_hops_along_the_plan(course):
    m, path, speed = course
    a, b = local(m, path, speed), local(m, path, speed)
    for seed in (0, 5):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        assert np.array_equal(oa["desired_goal"], ob["desired_goal"])
        assert np.array_equal(oa["achieved_goal"], ob["achieved_goal"])


@pytest.mark.parametrize(("kwargs", "error", "named"), [
    ({"hop_path": np.zeros((1, 2))}, ValueError, "hop_path must be (K >= 2, 2)"),
    ({"hop_path": [[0.0, 0.0], [0.0, np.nan]]}, ValueError, "hop_path must be"),
    ({"hop_path": [[0.0, 0.0], [0.0, 0.0]]}, ValueError, "no length"),
    ({"hop_path": [[0.0, 0.0], [0.5, 0.0]]}, LayoutError, "hop_path point 1"),
    ({"hop_path": [[0.0, 0.0], [0.01, 0.0]], "hop_path_speed": [0.1]}, ValueError,
     "hop_path_speed must be (2,)"),
    ({"hop_path_speed": [0.1, 0.2]}, ValueError, "hop_path_speed needs hop_path"),
])
def test_a_bad_hop_path_is_refused_by_name(course, kwargs, error, named):
    m = course[0]
    with pytest.raises(error, match=named.replace("(", r"\(").replace(")", r"\)")):
        gym.make("LabyrinthLocal-v0", maze=m, min_goal_dist=0.005, max_goal_dist=0.01,
                 **kwargs)
