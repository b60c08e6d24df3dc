"""Tests of rl/residual.py: the residual adds to the base policy's action."""

import numpy as np
import pytest

from rl.pointmass import PointMassGoalEnv
from rl.residual import ResidualAction


class Towards:
    """A base policy: full speed towards the goal along x."""

    def act(self, obs, goal):
        return np.array([np.sign(goal[0] - obs[0]), 0.0], dtype=np.float32)


def test_a_zero_residual_acts_as_the_base_and_a_residual_adds_scaled():
    env = ResidualAction(PointMassGoalEnv(max_step=0.1), Towards(), scale=0.5)
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.8, 0.0)})
    obs, *_ , info = env.step(np.zeros(2))
    np.testing.assert_allclose(obs["achieved_goal"], [0.1, 0.0], atol=1e-6)
    np.testing.assert_allclose(info["base_action"], [1.0, 0.0])
    obs, *_ = env.step(np.array([0.0, 1.0]))  # base (1, 0) + 0.5 * (0, 1)
    np.testing.assert_allclose(obs["achieved_goal"], [0.2, 0.05], atol=1e-6)
    obs, *_ = env.step(np.array([-1.0, 0.0]))  # 1 - 0.5: half a step
    np.testing.assert_allclose(obs["achieved_goal"], [0.25, 0.05], atol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(PointMassGoalEnv(), Towards(), scale=0.0)
