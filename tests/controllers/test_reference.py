"""The moving reference along a plan (controllers/reference.py)."""

from __future__ import annotations

import numpy as np

from controllers.cmpc import CREEP_DISTANCE, CREEP_SPEED
from controllers.reference import PathReference
from planners import speed_profile

PATH = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.2, 0.1]])


def _ref():
    prof = speed_profile(PATH, max_accel=0.4, max_speed=0.3)
    return PathReference(PATH, prof.speed_at, dt=0.01), prof


def test_progress_moves_forward_only_and_by_at_most_the_allowed_advance():
    ref, _ = _ref()
    assert ref.project((0.05, 0.01), max_advance=1.0) == np.float64(0.05)
    # A point behind does not move the progress back.
    assert ref.project((0.0, 0.0), max_advance=1.0) == 0.05
    # A point far ahead moves it by at most max_advance.
    assert abs(ref.project((0.1, 0.08), max_advance=0.01) - 0.06) < 1e-12


def test_reference_runs_along_the_path_at_the_profile_speed():
    ref, prof = _ref()
    ref.project((0.02, 0.0), max_advance=1.0)
    r = ref.reference(40)
    dense, _ = ref.point(np.linspace(0.0, ref.length, 4001))
    for p, v in zip(r.pos, r.vel, strict=True):
        # Each point is on the path; speeds never exceed the profile's top speed.
        assert np.linalg.norm(dense - p, axis=1).min() < 1e-4
        assert np.hypot(*v) <= prof.max_speed + 1e-9
    # Consecutive points are one step of the speed apart.
    steps = np.linalg.norm(np.diff(r.pos, axis=0), axis=1)
    assert steps.max() <= prof.max_speed * 0.01 + 1e-9


def test_reference_creeps_into_the_goal_and_stops_there():
    ref, _ = _ref()
    ref.project(PATH[-1] - (CREEP_DISTANCE / 2, 0.0), max_advance=1.0)
    r = ref.reference(200)
    assert np.hypot(*r.vel.T).max() <= CREEP_SPEED + 1e-9
    np.testing.assert_allclose(r.pos[-1], PATH[-1], atol=1e-4)  # it closes in on the goal
    assert np.hypot(*r.vel[-1]) < 1e-3


def test_start_speed_limits_the_first_reference_step():
    ref, _ = _ref()
    r = ref.reference(5, speed_now=0.0)
    assert np.hypot(*r.vel[0]) < 0.01  # from rest it accelerates, it does not jump
