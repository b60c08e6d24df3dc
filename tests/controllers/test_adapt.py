"""Online adaptation of cmpc's model (controllers/adapt.py) on the real simulated board."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from controllers import make_controller

CORNERS = ((0.08, -0.08), (0.08, 0.08), (-0.08, 0.08), (-0.08, -0.08))


def _drive(perturb, steps: int, **params):
    """cmpc with adaptation hopping between the corners of the open board (the env's own goal
    is out of the way), its estimates after each step."""
    env = gym.make("Labyrinth-v0", maze="open", perturb=perturb, max_episode_steps=steps + 1)
    try:
        ctl = make_controller("cmpc", env=env, adapt=True, **params)
        obs, _ = env.reset(seed=0, options={"start": (-0.08, -0.08), "goal": (0.0, 0.1)})
        ctl.reset(obs)
        delays, offsets = [], []
        for k in range(steps):
            obs, *_ = env.step(ctl.act(obs, CORNERS[(k // 120) % 4]))
            delays.append(ctl.adaptation.delay)
            offsets.append(ctl.adaptation.offset_deg)
        return np.array(delays), np.array(offsets), ctl
    finally:
        env.close()


@pytest.mark.slow
def test_a_tilt_offset_is_estimated_within_three_seconds():
    _, offsets, ctl = _drive({"tilt_offset_deg": (0.5, -0.3)}, 300)
    late = offsets[250:].mean(axis=0)  # the last half second
    assert late == pytest.approx([0.5, -0.3], abs=0.1)
    assert ctl.adaptation.delay == 0


@pytest.mark.slow
def test_an_extra_dead_time_is_found_and_predicted_through():
    delays, offsets, ctl = _drive({"actuator_delay_s": 0.04}, 300)
    assert delays[-1] == 4 and np.all(delays[-100:] == 4)  # found within 2 s, and kept
    assert ctl._delay == 4 and ctl._Gu.shape[1] == 4  # the prediction goes through it
    assert np.abs(offsets[-50:]).max() < 0.25  # and it is not taken for a slope


def test_the_nominal_board_is_left_nominal():
    delays, offsets, _ = _drive(None, 200)
    assert np.all(delays == 0)
    assert np.abs(offsets[-50:]).max() < 0.15


def test_bad_adaptation_parameters_are_refused():
    env = gym.make("Labyrinth-v0", maze="open")
    try:
        with pytest.raises(ValueError, match="max_delay"):
            make_controller("cmpc", env=env, adapt=True, adapt_params={"max_delay": -1})
        with pytest.raises(ValueError, match="disturbance_rate"):
            make_controller("cmpc", env=env, adapt=True,
                            adapt_params={"disturbance_rate": float("nan")})
        with pytest.raises(ValueError, match="model_fit"):
            make_controller("cmpc", env=env, model_fit="guess")
    finally:
        env.close()
