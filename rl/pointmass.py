"""A tiny goal-conditioned point-mass task: a fast sanity check for DDPG + HER.

The point lives in ``[-1, 1]^2``. With ``double_integrator=False`` the action is a velocity
(``pos += max_step * action``); with ``True`` it is an acceleration (``vel += accel * dt *
action``, ``pos += dt * vel``), which resembles the tilting board where tilt accelerates the ball.
The reward is sparse: ``0`` within ``tolerance`` of the goal, ``-1`` otherwise, and
:meth:`PointMassGoalEnv.compute_reward` is vectorised over a leading axis as HER needs.

With ``velocity_goals=True`` (a double integrator) a goal is a position and a velocity, as on
the board's velocity-goal task: ``achieved_goal`` is ``(x, y, vx, vy)`` and success also needs
the velocity within ``velocity_tolerance`` of the goal's (a drawn goal is at rest: stop there).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class PointMassGoalEnv(gym.Env):
    """Reach a random goal with a point mass in the unit square.

    Observations are dicts of float32 arrays: ``observation`` (position ``(2,)``, plus velocity
    for the double integrator), ``achieved_goal`` (position ``(2,)``) and ``desired_goal``
    (``(2,)``).

    Args:
        max_episode_steps: steps before the episode is truncated.
        tolerance: success distance to the goal (square units).
        max_step: position change per step at full action (kinematic mode).
        double_integrator: the action accelerates the point instead of moving it.
        dt: step duration of the double integrator (s).
        accel: acceleration at full action (units / s^2).
        max_speed: speed limit of the double integrator per axis (units / s).
        terminate_on_success: end the episode (``terminated``) when the goal is reached.
        velocity_goals: goals ``(x, y, vx, vy)``; needs ``double_integrator``.
        velocity_tolerance: velocity-goal success: the largest velocity error (units / s).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        max_episode_steps: int = 50,
        tolerance: float = 0.1,
        max_step: float = 0.1,
        double_integrator: bool = False,
        dt: float = 0.1,
        accel: float = 2.0,
        max_speed: float = 2.0,
        terminate_on_success: bool = True,
        velocity_goals: bool = False,
        velocity_tolerance: float = 0.2,
    ) -> None:
        if velocity_goals and not double_integrator:
            raise ValueError("velocity_goals needs double_integrator=True (a point with a "
                             "velocity)")
        self.velocity_goals = bool(velocity_goals)
        self.velocity_tolerance = float(velocity_tolerance)
        self.max_episode_steps = int(max_episode_steps)
        self.tolerance = float(tolerance)
        self.max_step = float(max_step)
        self.double_integrator = bool(double_integrator)
        self.dt, self.accel, self.max_speed = float(dt), float(accel), float(max_speed)
        self.terminate_on_success = bool(terminate_on_success)
        high = [1.0, 1.0, self.max_speed, self.max_speed] if self.double_integrator else [1.0, 1.0]
        high = np.asarray(high, dtype=np.float32)
        box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        if self.velocity_goals:
            v = self.max_speed
            box = spaces.Box(np.array([-1, -1, -v, -v], np.float32),
                             np.array([1, 1, v, v], np.float32), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(-high, high, dtype=np.float32),
                "achieved_goal": box,
                "desired_goal": box,
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._pos = np.zeros(2)
        self._vel = np.zeros(2)
        self._goal = np.zeros(2)
        self._steps = 0

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> Any:
        """Sparse reward ``-(not reached)``, float32 ``(...)`` for goals ``(..., 2)`` (or
        ``(..., 4)`` with velocity goals: the velocity within ``velocity_tolerance`` too)."""
        a, g = np.asarray(achieved_goal), np.asarray(desired_goal)
        ok = np.linalg.norm(a[..., :2] - g[..., :2], axis=-1) <= self.tolerance
        if self.velocity_goals:
            ok &= np.linalg.norm(a[..., 2:] - g[..., 2:], axis=-1) <= self.velocity_tolerance
        return -(~ok).astype(np.float32)

    def _obs(self) -> dict[str, np.ndarray]:
        state = np.concatenate([self._pos, self._vel]) if self.double_integrator else self._pos
        achieved, goal = self._pos, self._goal
        if self.velocity_goals:
            achieved = np.concatenate([self._pos, self._vel])
            goal = np.concatenate([self._goal, np.zeros(2)])
        return {
            "observation": state.astype(np.float32),
            "achieved_goal": achieved.astype(np.float32),
            "desired_goal": goal.astype(np.float32),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Random start and goal at least ``tolerance`` apart (or ``options`` "start" / "goal")."""
        super().reset(seed=seed)
        options = options or {}
        self._pos = self.np_random.uniform(-1.0, 1.0, size=2)
        self._goal = self.np_random.uniform(-1.0, 1.0, size=2)
        while np.linalg.norm(self._pos - self._goal) <= self.tolerance:
            self._goal = self.np_random.uniform(-1.0, 1.0, size=2)
        if "start" in options:
            self._pos = np.asarray(options["start"], dtype=np.float64)
        if "goal" in options:
            self._goal = np.asarray(options["goal"], dtype=np.float64)
        self._vel = np.zeros(2)
        self._steps = 0
        return self._obs(), {"is_success": False}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,) or not np.isfinite(action).all():
            raise ValueError(f"PointMassGoalEnv.step: need a finite (2,) action, got {action}")
        action = np.clip(action, -1.0, 1.0)
        if self.double_integrator:
            self._vel = np.clip(self._vel + self.accel * self.dt * action, -self.max_speed,
                                self.max_speed)
            self._pos = self._pos + self.dt * self._vel
            hit = np.abs(self._pos) > 1.0
            self._vel[hit] = 0.0  # inelastic walls
        else:
            self._pos = self._pos + self.max_step * action
        self._pos = np.clip(self._pos, -1.0, 1.0)
        self._steps += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], None))
        success = reward == 0.0
        terminated = success and self.terminate_on_success
        truncated = self._steps >= self.max_episode_steps and not terminated
        return obs, reward, terminated, truncated, {"is_success": success}
