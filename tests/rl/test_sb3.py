"""The SB3 glue (rl/sb3.py): a real SB3 model as the low level behind the plan follower."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from rl.sb3 import SB3LowLevel

sb3 = pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def model():
    env = gym.make("LabyrinthLocal-v0", maze="classic")
    m = sb3.TD3("MultiInputPolicy", env, seed=0, policy_kwargs={"net_arch": [16]})
    yield m
    env.close()


def test_the_waypoint_is_the_models_goal(model):
    env = gym.make("Labyrinth-v0", maze="classic")
    obs, _ = env.reset(seed=0)
    low = SB3LowLevel(model)
    for target in ([0.05, -0.02], [-0.1, 0.1]):
        want, _ = model.predict({**obs, "desired_goal": np.float32(target)}, deterministic=True)
        assert np.allclose(low.act(obs, np.array(target)), want)
    a, b = low.act(obs, np.array([0.1, 0.0])), low.act(obs, np.array([-0.1, 0.0]))
    assert not np.allclose(a, b)  # the goal reaches the network
    env.close()


def test_sb3_low_level_follows_a_convex_plan(model):
    from controllers import PlanFollower
    from experiments.evaluation import run_episode

    env = gym.make("Labyrinth-v0", maze="classic", max_episode_steps=40)
    seen = []

    class Spy(SB3LowLevel):
        def act(self, obs, target_xy):
            seen.append(np.array(target_xy))
            return super().act(obs, target_xy)

    follower = PlanFollower(maze=env.unwrapped.maze, planner="convex", low=Spy(model), env=env)
    ep = run_episode(env, follower, seed=0)
    env.close()
    assert ep.record["steps"] == 40 and ep.record["waypoints"] >= 3
    plan = ep.paths[0]
    # every goal handed to the model is a waypoint of the plan, the first one after the start
    assert all(np.min(np.linalg.norm(plan - t, axis=1)) < 1e-9 for t in seen)
    assert np.allclose(seen[0], plan[1])


def test_a_model_of_another_kind_is_refused():
    env = gym.make("CartPole-v1")
    m = sb3.PPO("MlpPolicy", env, seed=0, n_steps=8, batch_size=8)
    with pytest.raises(ValueError, match="desired_goal"):
        SB3LowLevel(m)
    with pytest.raises(TypeError, match="predict"):
        SB3LowLevel(object())
