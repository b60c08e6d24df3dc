"""Tests of rl/tracking.py: episodes behind the plan follower, the goal its reference."""

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from controllers import make_controller
from controllers.ddpg import ahead_goal
from experiments.training import course_graph, course_hops, training_hard_board
from rl.demos import TeacherPolicy
from rl.tracking import FollowerGoals

SEED, SIZE = 2200, (0.276, 0.231)  # a hard training board (the suite's hard family uses 1-8)


@pytest.fixture(scope="module")
def board():
    m = training_hard_board(SEED, SIZE)
    return m, course_hops(m), course_graph(m)


def tracking_env(board, **kw):
    m, hops, graph = board
    env = gym.make("LabyrinthLocal-v0", maze=m, goal_velocity=True, min_goal_dist=0.015,
                   max_goal_dist=0.1, goal_tolerance=0.004, velocity_tolerance=0.005,
                   velocity_rel_tolerance=0.1, max_steps=400, **hops).unwrapped
    return FollowerGoals(env, graph, stretch=0.3, ahead_steps=2, max_steps=400, **kw)


def test_the_goal_is_the_followers_reference_two_steps_on_refreshed_every_two_steps(board):
    env = tracking_env(board)
    obs, _ = env.reset(seed=1)
    np.testing.assert_allclose(obs["desired_goal"], ahead_goal(env.reference, 2), atol=1e-6)
    plan = env.follower.path  # the stretch of the course plan: 0.3 m from the ball
    assert np.hypot(*np.diff(plan, axis=0).T).sum() == pytest.approx(0.3, abs=1e-6)
    np.testing.assert_allclose(plan[0], obs["achieved_goal"][:2], atol=1e-6)
    np.testing.assert_allclose(plan[-1], env.end, atol=1e-9)
    goals = [obs["desired_goal"]]
    for _ in range(6):
        obs, *_ = env.step(np.array([0.3, 0.0], dtype=np.float32))
        goals.append(obs["desired_goal"])
    # Steps 1, 3, 5 keep the goal of the step before; 2, 4, 6 take the reference's new one.
    for k in (1, 3, 5):
        assert np.array_equal(goals[k], goals[k - 1])
    np.testing.assert_allclose(goals[6], ahead_goal(env.reference, 2), atol=1e-6)


def test_a_ball_that_stays_put_misses_every_goal(board):
    env = tracking_env(board)
    env.reset(seed=2)
    rewards, speeds = [], []
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        rewards.append(reward)
        speeds.append(float(np.hypot(*obs["desired_goal"][2:])))
        assert not terminated and not info["is_success"]
    assert rewards == [-1.0] * 20  # the goal asks for the boost over the ball's speed
    assert min(speeds) >= 0.01  # above the velocity tolerance of 5 mm/s


def test_cmpc_handed_the_followers_reference_tracks_a_stretch_without_falling(board):
    env = tracking_env(board)
    teacher = TeacherPolicy(make_controller("cmpc", env=env.unwrapped), env, hold=2)
    obs, _ = env.reset(seed=3)
    tracked, steps = 0, 0
    while True:
        action = teacher.act(obs["observation"], obs["desired_goal"])
        for _ in range(2):  # the action repeat
            obs, reward, terminated, truncated, info = env.step(action)
            tracked += info["tracked"]
            steps += 1
            if terminated or truncated:
                break
        if terminated or truncated:
            break
    assert not info["fell"] and not info["hole"]
    assert tracked / steps >= 0.5


def test_the_same_seed_gives_the_same_goals(board):
    a, b = tracking_env(board), tracking_env(board)
    for seed in (0, 4):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        assert np.array_equal(oa["desired_goal"], ob["desired_goal"])


def test_bad_settings_are_refused_by_name(board):
    m, hops, graph = board
    plain = gym.make("LabyrinthLocal-v0", maze=m, goal_velocity=True, min_goal_dist=0.015,
                     max_goal_dist=0.1).unwrapped
    with pytest.raises(ValueError, match="hop_path"):
        FollowerGoals(plain, graph, 0.3, 2, 100)
    base = tracking_env(board).env
    for bad, named in (({"stretch": 0.0}, "stretch"), ({"boost": -0.1}, "boost"),
                       ({"behind": float("nan")}, "behind"), ({"ahead_steps": 0}, "ahead_steps")):
        args = {"graph": graph, "stretch": 0.3, "ahead_steps": 2, "max_steps": 100, **bad}
        with pytest.raises(ValueError, match=named):
            FollowerGoals(base, **args)
