"""Tests of rl/normalizer.py."""

import numpy as np
import pytest

from rl.normalizer import Normalizer


def test_running_statistics_match_numpy_over_chunks():
    rng = np.random.default_rng(0)
    data = rng.normal(loc=[3.0, -1.0, 100.0], scale=[2.0, 0.1, 30.0], size=(1003, 3))
    norm = Normalizer(3)
    start = 0
    while start < len(data):
        size = int(rng.integers(1, 50))
        norm.update(data[start : start + size])
        start += size
    assert norm.count == len(data)
    np.testing.assert_allclose(norm.mean, data.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(norm.std, data.std(axis=0), rtol=1e-10)
    out = norm.normalize(data)
    assert out.dtype == np.float32
    np.testing.assert_allclose(out.mean(axis=0), 0.0, atol=1e-5)
    np.testing.assert_allclose(out.std(axis=0), 1.0, atol=1e-4)


def test_normalize_clips_and_floors_the_std():
    norm = Normalizer(2, eps=0.5, clip=3.0)
    norm.update(np.array([[0.0, 1.0], [0.0, 1.0]]))  # constant features: std 0
    np.testing.assert_array_equal(norm.normalize(np.array([1.0, 1.0])), [2.0, 0.0])  # / eps
    np.testing.assert_array_equal(norm.normalize(np.array([100.0, -100.0])), [3.0, -3.0])


def test_state_dict_round_trip():
    norm = Normalizer(2)
    norm.update(np.random.default_rng(1).normal(size=(50, 2)))
    other = Normalizer(2)
    other.load_state_dict(norm.state_dict())
    x = np.array([[0.3, -2.0]])
    np.testing.assert_array_equal(other.normalize(x), norm.normalize(x))
    assert other.count == 50
    with pytest.raises(ValueError, match="size 2 does not match 3"):
        Normalizer(3).load_state_dict(norm.state_dict())


def test_update_refuses_nan():
    with pytest.raises(ValueError, match="NaN"):
        Normalizer(2).update(np.array([[0.0, np.nan]]))
