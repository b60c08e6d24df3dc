"""Minimum-time lines through a corridor: inside it, within the board's limits, faster than the
taut path, deterministic, failing by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

import planners
from planners.corridor import corridor_of
from planners.trajectory import (
    Limits,
    TrajectoryError,
    _samples,
    racing_line,
    speeds,
)

from .test_corridor import R, l_board

ACCEL = 0.6 * planners.max_accel_for_tilt(math.radians(5.0))
JERK = 9.0


@pytest.fixture(scope="module")
def l_corridor():
    m = l_board()
    g = planners.build("convex", m, clearance=R + 1e-3, hole_clearance=1e-3, seed=0)
    return m, corridor_of(g, g.plan(m.start_xy, m.goal_xy))


@pytest.fixture(scope="module")
def l_line(l_corridor):
    _, cor = l_corridor
    return racing_line(cor, Limits(accel=ACCEL, max_speed=0.5, jerk=JERK))


def test_the_line_stays_in_its_regions_and_is_exactly_free(l_corridor, l_line):
    m, cor = l_corridor
    tr = l_line
    assert len(tr.regions) == len(tr.points) - 1
    for k, j in enumerate(tr.regions):
        r = cor.regions[j]
        assert r.contains(tr.points[k], 1e-9) and r.contains(tr.points[k + 1], 1e-9)
    assert m.geometry.segment_clear(tr.points[:-1], tr.points[1:], R + 1e-3, 1e-3).all()
    np.testing.assert_allclose(tr.points[[0, -1]], cor.path[[0, -1]], atol=1e-9)


def test_the_speeds_keep_the_box_limits_and_the_jerk(l_line):
    tr = l_line
    acc = tr.accelerations()
    # per axis (a box, not a circle): the diagonal may use both axes at once; within the
    # passes' discretisation (one-sided differences every 4 mm, here estimated centrally)
    assert np.abs(acc[1:-1]).max() <= ACCEL * 1.1
    both = (np.abs(acc) > 0.8 * ACCEL).all(axis=1)
    assert both.any()  # somewhere both axes work near their limit at once
    dt = np.diff(tr.t)
    rate = np.abs(np.diff(acc, axis=0)).max(axis=1) / dt
    assert np.percentile(rate[1:-1], 95) <= JERK * 1.1
    assert tr.v.max() <= 0.5 + 1e-9 and tr.v[0] == 0.0 and tr.v[-1] == 0.0
    assert np.all(np.diff(tr.t) > 0)


def test_the_racing_line_beats_the_taut_path_and_swings_wide_of_the_hole(l_corridor, l_line):
    m, cor = l_corridor
    init, _, _ = _samples(cor, 0.004)
    lim = Limits(accel=ACCEL, max_speed=0.5, jerk=JERK)
    _, _, t_taut = speeds(init, lim)
    assert l_line.duration < 0.95 * t_taut[-1]  # one turn: about 10 % faster
    hole = m.geometry.holes[0]  # beyond the outer corner of the turn
    d_line = np.hypot(*(l_line.points - hole[:2]).T).min() - hole[2]
    d_taut = np.hypot(*(init - hole[:2]).T).min() - hole[2]
    assert d_line >= d_taut - 1e-6 and d_line >= 1e-3 + 1e-3  # the margin, where there is room


def test_same_input_same_line(l_corridor, l_line):
    _, cor = l_corridor
    again = racing_line(cor, Limits(accel=ACCEL, max_speed=0.5, jerk=JERK))
    np.testing.assert_array_equal(again.points, l_line.points)
    np.testing.assert_array_equal(again.v, l_line.v)


def test_reoptimising_from_the_ball_starts_there_and_stays_inside(l_corridor, l_line):
    _, cor = l_corridor
    k = len(l_line.points) // 3
    ball = l_line.points[k] + np.array([0.0, 0.0006])
    tr = l_line.reoptimize(ball, 0.05)
    np.testing.assert_allclose(tr.points[0], ball)
    assert tr.v[0] == pytest.approx(0.05, abs=1e-9)
    for i, j in enumerate(tr.regions):
        assert cor.regions[j].contains(tr.points[i], 1e-9)
        assert cor.regions[j].contains(tr.points[i + 1], 1e-9)
    with pytest.raises(TrajectoryError, match="outside the corridor regions"):
        l_line.reoptimize(np.array([0.06, -0.06]), 0.05)


def test_bad_inputs_are_named(l_corridor):
    _, cor = l_corridor
    lim = Limits(accel=ACCEL)
    with pytest.raises(ValueError, match="unknown trajectory solver 'cplex'"):
        racing_line(cor, lim, solver="cplex")
    with pytest.raises(ValueError, match="ds must be positive"):
        racing_line(cor, lim, ds=0.0)
    with pytest.raises(ValueError, match="Limits.accel"):
        Limits(accel=-1.0)
    with pytest.raises(TrajectoryError, match="clarabel.*1 iterations"):
        racing_line(cor, lim, max_iter=1)
