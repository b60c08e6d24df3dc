"""Residual learning over a base low level (Johannink et al. 2019, "Residual Reinforcement
Learning for Robot Control").

The policy's action is a correction: the env applies ``clip(a_base + scale * a_policy)``, where
``a_base`` is the base low level's action for the same observation and goal (e.g. ``cmpc`` through
:class:`rl.demos.TeacherPolicy`). The replay buffer keeps the policy's own action, so the critic
learns the value of the correction; a policy that outputs 0 acts as the base. The ``ddpg``
controller runs a residual checkpoint the same way (its ``extra["residual"]``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class ResidualAction(gym.Wrapper):
    """Adds a base policy's action to the agent's (scaled) before the env steps.

    Wrap it outside the action repeat: the base acts once per agent step, as the policy does.

    Args:
        env: the goal env (its dict observations feed the base).
        base: ``act(obs_vector, goal) -> (2,)`` in ``[-1, 1]``.
        scale: the residual's full scale in action units (``(0, 2]``).
    """

    def __init__(self, env: gym.Env, base, scale: float = 0.5) -> None:
        super().__init__(env)
        if not (np.isfinite(scale) and 0.0 < float(scale) <= 2.0):
            raise ValueError(f"residual scale must lie in (0, 2], got {scale!r}")
        self.base, self.scale = base, float(scale)
        self._obs: dict | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        if hasattr(self.base, "low") and hasattr(self.base.low, "reset"):
            self.base.low.reset(None)
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("ResidualAction: step before reset")
        a_base = np.asarray(self.base.act(self._obs["observation"], self._obs["desired_goal"]),
                            dtype=np.float64)
        a = np.clip(a_base + self.scale * np.asarray(action, dtype=np.float64), -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(a.astype(np.float32))
        self._obs = obs
        return obs, reward, terminated, truncated, {**info, "base_action": a_base}
