"""Tests of rl/pointmass.py."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rl  # noqa: F401  (registers PointMassGoal-v0)
from rl.pointmass import PointMassGoalEnv


@pytest.mark.parametrize("double_integrator", [False, True])
def test_passes_the_gymnasium_checker(double_integrator):
    check_env(PointMassGoalEnv(double_integrator=double_integrator), skip_render_check=True)


def test_batched_and_scalar_rewards_agree():
    env = PointMassGoalEnv(tolerance=0.1)
    rng = np.random.default_rng(0)
    achieved = rng.uniform(-1, 1, size=(200, 2))
    desired = achieved + rng.normal(scale=0.1, size=(200, 2))
    batched = env.compute_reward(achieved, desired, {})
    assert batched.shape == (200,)
    scalar = [env.compute_reward(a, d, {}) for a, d in zip(achieved, desired, strict=True)]
    np.testing.assert_array_equal(batched, scalar)
    expected = np.where(np.linalg.norm(achieved - desired, axis=1) <= 0.1, 0.0, -1.0)
    np.testing.assert_array_equal(batched, expected)
    assert 0 < (batched == 0).sum() < 200


def test_reaching_the_goal_succeeds_and_terminates():
    env = PointMassGoalEnv(max_step=0.1, tolerance=0.1)
    obs, _ = env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.35, 0.0)})
    rewards = []
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        rewards.append(reward)
    assert rewards == [-1.0, -1.0, 0.0]
    assert terminated and not truncated and info["is_success"]
    np.testing.assert_allclose(obs["achieved_goal"], [0.3, 0.0], atol=1e-6)


def test_time_limit_truncates():
    env = PointMassGoalEnv(max_episode_steps=5)
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.9, 0.9)})
    ends = [env.step(np.array([-1.0, -1.0]))[2:4] for _ in range(5)]
    assert ends == [(False, False)] * 4 + [(False, True)]


def test_same_seed_same_episode_and_registered_id():
    env = gym.make("PointMassGoal-v0")
    first, _ = env.reset(seed=3)
    second, _ = PointMassGoalEnv().reset(seed=3)
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])
    assert env.unwrapped.compute_reward(first["achieved_goal"], first["desired_goal"], {}) == -1
