"""Tiny external policies for the tests: importable classes with only reset/act."""

from __future__ import annotations

import numpy as np


class SteerPolicy:
    """A proportional-derivative steer on the ball's position history: no physics, no dt.

    Args:
        gain: action per metre of error.
        damping: action per (m/step) of the ball's last move.
    """

    def __init__(self, gain: float = 12.0, damping: float = 1.5) -> None:
        self.gain, self.damping = float(gain), float(damping)
        self.resets = 0

    def reset(self, obs: dict) -> None:
        self.resets += 1

    def act(self, obs: dict, target_xy) -> np.ndarray:
        v = np.asarray(obs["observation"], dtype=float)
        p, prev = v[6:8], v[4:6]
        step = p - prev
        a = self.gain * (np.asarray(target_xy, float) - p) - self.damping * 100.0 * step
        return np.clip(a, -1.0, 1.0).astype(np.float32)


class NoAct:
    """Not a policy: it cannot act."""

    def reset(self, obs: dict) -> None:
        pass
