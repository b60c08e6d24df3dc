"""experiments/stats.py: IQM, stratified bootstrap intervals, probability of improvement."""

from __future__ import annotations

import numpy as np
import pytest

from experiments import stats


def test_iqm_is_the_mean_of_the_middle_half():
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0])
    assert stats.iqm(x) == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))
    assert stats.iqm([np.nan, 1.0, 1.0]) == 1.0
    assert np.isnan(stats.iqm([np.nan]))


def test_interval_covers_the_truth_and_narrows_with_more_runs():
    rng = np.random.default_rng(3)
    few = rng.normal(0.5, 0.1, size=(5, 4))
    many = rng.normal(0.5, 0.1, size=(80, 4))
    a = stats.interval(few, stats.mean, reps=500, rng=0)
    b = stats.interval(many, stats.mean, reps=500, rng=0)
    assert a.low <= 0.5 <= a.high
    assert b.low <= 0.5 <= b.high
    assert (b.high - b.low) < (a.high - a.low)
    assert a.runs == 5 and a.tasks == 4


def test_stratified_bootstrap_keeps_each_task():
    # task 0 always scores 0, task 1 always 1: any stratified resample has mean exactly 0.5
    m = np.zeros((6, 2))
    m[:, 1] = 1.0
    boot = stats.stratified_bootstrap(m, stats.mean, reps=200, rng=1)
    assert np.allclose(boot, 0.5)


def test_same_seed_same_interval_and_one_run_is_a_point():
    m = np.random.default_rng(0).random((5, 3))
    assert stats.interval(m, rng=7) == stats.interval(m, rng=7)
    one = stats.interval(m[:1])
    assert one.low == one.value == one.high


def test_probability_of_improvement():
    better = np.full((5, 3), 1.0)
    worse = np.zeros((5, 3))
    assert stats.probability_of_improvement(better, worse, reps=100).value == 1.0
    assert stats.probability_of_improvement(worse, better, reps=100).value == 0.0
    same = stats.probability_of_improvement(worse, worse, reps=100)
    assert same.value == 0.5
    with pytest.raises(ValueError, match="same tasks"):
        stats.probability_of_improvement(better, worse[:, :2])


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="matrix"):
        stats.interval(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="confidence"):
        stats.interval(np.zeros((3, 2)), confidence=1.5)
