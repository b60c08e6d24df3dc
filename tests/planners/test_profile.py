import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import max_accel_for_tilt, speed_profile


def test_accel_of_a_tilt():
    assert max_accel_for_tilt(math.radians(5)) == pytest.approx(0.611, abs=1e-3)
    with pytest.raises(ValueError, match="tilt"):
        max_accel_for_tilt(-0.1)


paths = st.integers(0, 10_000).map(
    lambda s: np.cumsum(np.random.default_rng(s).uniform(-0.05, 0.05, size=(8, 2)), axis=0))


@settings(max_examples=40, deadline=None)
@given(path=paths, a=st.floats(0.1, 2.0), vmax=st.floats(0.05, 1.0),
       v0=st.floats(0.0, 0.3), v1=st.floats(0.0, 0.3))
def test_profile_properties(path, a, vmax, v0, v1):
    p = speed_profile(path, a, vmax, end_speed=v1, start_speed=v0)
    assert (p.v <= vmax + 1e-12).all() and (p.v >= 0).all()
    assert p.v[0] <= min(v0, vmax) + 1e-12 and p.v[-1] <= min(v1, vmax) + 1e-12
    dv2 = np.abs(np.diff(p.v**2)) / np.maximum(np.diff(p.s), 1e-15)
    assert (dv2 <= 2 * a * (1 + 1e-9)).all()
    s, v = p.sample(0.002)
    assert (v <= vmax + 1e-12).all()
    assert (np.abs(np.diff(v**2)) <= 2 * a * np.diff(s) * (1 + 1e-6) + 1e-12).all()


def test_given_speeds_at_the_ends_when_reachable():
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    p = speed_profile(path, 1.0, 0.5, end_speed=0.1, start_speed=0.2)
    assert p.v[0] == pytest.approx(0.2) and p.v[-1] == pytest.approx(0.1)
    assert p.speed_at(0.5) == pytest.approx(0.5)  # top speed in the middle


def test_sharper_corners_are_slower():
    speeds = []
    for deg in (20, 60, 100, 140, 179):
        t = math.radians(deg)
        path = np.array([[-1.0, 0.0], [0.0, 0.0], [math.cos(t) * -1 * -1, math.sin(t)]])
        path[2] = [math.cos(t), math.sin(t)]
        speeds.append(speed_profile(path, 0.6, 5.0).v[1])
    assert all(a > b for a, b in zip(speeds, speeds[1:], strict=False))


def test_bad_input_named():
    with pytest.raises(ValueError, match="max_speed"):
        speed_profile([[0, 0], [1, 0]], 0.5, -1.0)
    with pytest.raises(ValueError, match="path"):
        speed_profile([[0, 0]], 0.5, 1.0)


@pytest.mark.parametrize("room", [float("nan"), -0.01, float("inf"), np.float64(-0.001)])
def test_a_corner_room_that_is_not_a_length_is_refused(room):
    corner = np.array([[0.0, 0.0], [0.05, 0.0], [0.05, 0.05]])
    with pytest.raises(ValueError, match="corner_room must be a non-negative finite number"):
        speed_profile(corner, 0.5, 0.3, corner_room=room)
    assert np.isfinite(speed_profile(corner, 0.5, 0.3, corner_room=0.0).v).all()
