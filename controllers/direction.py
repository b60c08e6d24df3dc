"""The direction-vector controller (reference, section 4.2.1).

Each step the vector from the ball to the target, scaled by a small gain, is added to the previous
command, and the command is limited in size::

    cmd_t = clip(leak * cmd_{t-1} + gain * (target - ball), -limit, +limit)

The reference adds the direction vector to the previous command and limits it at 4 (degrees).
It accounts for neither inertia nor the board's dynamics, so its gains must stay small; it is the
naive baseline the other controllers improve on. ``leak`` < 1 lets the accumulated command decay
(``leak = 1`` is the reference's pure accumulation, which winds up and keeps the ball circling);
``damping`` optionally subtracts a share of the velocity (0 by default, as in the reference).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.base import Controller, Physics, read_state


class DirectionController(Controller):
    """Tilt along the direction to the target, accumulated and limited (reference, 4.2.1).

    Args:
        physics: the board's physics (dt, full-scale tilt).
        gain: command added per step per metre of distance, deg/m.
        leak: share of the previous command kept each step, in [0, 1].
        limit_deg: largest commanded tilt per axis, degrees.
        damping: command subtracted per m/s of ball velocity, deg/(m/s) (0: the reference).
    """

    name = "direction"

    def __init__(
        self,
        physics: Physics,
        gain: float = 3.0,
        leak: float = 0.9,
        limit_deg: float = 4.0,
        damping: float = 0.0,
    ) -> None:
        super().__init__(physics)
        if not 0.0 <= leak <= 1.0:
            raise ValueError(f"leak must lie in [0, 1], got {leak}")
        if gain <= 0 or limit_deg <= 0 or damping < 0:
            raise ValueError(
                f"need gain > 0, limit_deg > 0, damping >= 0; got {gain}, {limit_deg}, {damping}"
            )
        self.gain, self.leak = float(gain), float(leak)
        self.limit = math.radians(limit_deg)
        self.damping = math.radians(damping)
        self._cmd = np.zeros(2)

    def reset(self, obs: dict) -> None:
        self._cmd = np.zeros(2)

    def act(self, obs: dict, target_xy) -> np.ndarray:
        state = read_state(obs["observation"], self.dt)
        direction = self.target(target_xy) - state.pos
        step = math.radians(self.gain) * direction - self.damping * state.vel
        self._cmd = np.clip(self.leak * self._cmd + step, -self.limit, self.limit)
        return self.tilt_to_action(self._cmd)
