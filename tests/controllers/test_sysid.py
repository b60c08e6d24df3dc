"""Identification of the actuator and the ball from recordings (controllers/sysid.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import sysid
from controllers.base import Physics
from controllers.dynamics import SamplePlan, collect
from controllers.mpc import identify
from maze.layout import Maze
from maze.perturb import Perturbation

PERTURB = {"actuator_delay_s": 0.04, "backlash_deg": 0.2, "tilt_rate_scale": 0.5,
           "friction_scale": 4.0, "restitution_scale": 2.0}


@pytest.fixture(scope="module")
def recordings():
    ph = Physics.default()
    values = Perturbation.of(PERTURB).sample(np.random.default_rng(0))
    nominal = collect(ph, SamplePlan(n_commands=100, seed=5))
    perturbed = collect(ph, SamplePlan(n_commands=100, seed=5), perturb=values)
    test = collect(ph, SamplePlan(n_commands=100, hold_steps=20, max_tilt_deg=5.0, seed=6),
                   perturb=values)
    return ph, nominal, perturbed, test


@pytest.mark.slow
def test_the_actuator_and_the_ball_are_identified_from_recordings(recordings):
    ph, nominal, perturbed, _ = recordings
    a0 = sysid.identify_actuator(nominal)
    assert a0.delay == 0 and a0.backlash == 0.0
    assert a0.kp == pytest.approx(ph.pid_gains[0], rel=0.1)
    assert a0.max_rate == pytest.approx(ph.max_speed, rel=0.02)
    a1 = sysid.identify_actuator(perturbed)
    assert a1.delay == 4  # 40 ms
    assert math.degrees(a1.backlash) == pytest.approx(0.2, rel=0.15)
    assert a1.max_rate == pytest.approx(0.5 * ph.max_speed, rel=0.02)
    assert a1.lift_speed == pytest.approx(0.5 * 0.3, rel=0.05)
    b0 = sysid.identify_ball(nominal, ph.radius)
    b1 = sysid.identify_ball(perturbed, ph.radius)
    assert b0.gain == pytest.approx(5 / 7 * 9.81, rel=0.05)  # a rolling solid sphere
    assert b1.rolling > 2.5 * b0.rolling > 0  # four times the rolling friction
    assert b1.restitution > 1.4 * b0.restitution > 0.2


@pytest.mark.slow
def test_the_identified_model_predicts_a_second_ahead_better(recordings):
    ph, _, perturbed, test = recordings
    geometry = Maze.named("open").geometry
    board = sysid.identify_board(perturbed, ph.radius, geometry)
    before = sysid.prediction_error(test, linear=identify(perturbed))["error"]
    after = sysid.prediction_error(test, model=board, geometry=geometry)["error"]
    assert len(after) == len(before) >= 10
    assert np.median(after) < 0.7 * np.median(before)
    lin = board.linear()  # the small-signal model: a tilt that follows without overshoot
    assert lin.B[2, 0] / (1 - lin.A[2, 2]) == pytest.approx(1.0)
    assert lin.acc_per_rad == pytest.approx(board.ball.gain)


def test_too_few_recordings_are_refused():
    ph = Physics.default()
    few = collect(ph, SamplePlan(n_commands=3, seed=0))
    with pytest.raises(ValueError, match="at least 5"):
        sysid.identify_actuator(few)
    with pytest.raises(ValueError, match="longer than"):
        sysid.prediction_error(few, horizon=500, linear=identify(collect(
            ph, SamplePlan(n_commands=20, seed=1))))
