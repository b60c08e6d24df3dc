import numpy as np
import pytest

from controllers import make_controller
from controllers.base import Physics
from controllers.dynamics import CACHE_ENV, SamplePlan, load_or_collect
from controllers.knn import ClusterLookup
from tests.controllers.helpers import N_COMMANDS, drive


def test_lookup_returns_the_command_of_the_nearest_acceleration():
    centroids = np.array([
        [0.5, 0.0, 0.07, 0.0],
        [-0.5, 0.0, -0.07, 0.0],
        [0.0, 0.5, 0.0, 0.07],
        [0.3, 0.3, 0.04, 0.05],
    ])
    nearest = ClusterLookup(centroids, k=1)
    np.testing.assert_array_equal(nearest([0.45, 0.05]), [0.07, 0.0])
    np.testing.assert_array_equal(nearest([-0.2, 0.0]), [-0.07, 0.0])
    np.testing.assert_array_equal(nearest([0.25, 0.35]), [0.04, 0.05])
    # An exact hit returns that cluster's command even when interpolating over more.
    np.testing.assert_array_equal(ClusterLookup(centroids, k=3)([0.0, 0.5]), [0.0, 0.07])
    # Interpolation weights the nearer cluster more.
    mid = ClusterLookup(centroids[:2], k=2)([0.25, 0.0])
    assert 0.0 < mid[0] < 0.07


def test_lookup_refuses_bad_centroids():
    with pytest.raises(ValueError, match=r"\(K, 4\)"):
        ClusterLookup(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="k must be"):
        ClusterLookup(np.zeros((3, 4)), k=5)


def test_fit_recovers_a_linear_map():
    rng = np.random.default_rng(0)
    cmd = rng.uniform(-0.1, 0.1, size=(3000, 2))
    quads = np.hstack([7.0 * cmd, cmd])
    lookup = ClusterLookup.fit(quads, n_clusters=60, k=4, rng=np.random.default_rng(1))
    for acc in ([0.3, -0.2], [-0.1, 0.4], [0.0, 0.0]):
        np.testing.assert_allclose(lookup(acc), np.asarray(acc) / 7.0, atol=0.01)


def test_samples_are_cached_per_physics(tmp_path, monkeypatch):
    dynamics_cache = tmp_path / "cache"
    monkeypatch.setenv(CACHE_ENV, str(dynamics_cache))
    plan = SamplePlan(n_commands=8, hold_steps=20, settle_steps=2)
    steel = Physics.default("steel")
    first = load_or_collect(steel, plan)
    files = sorted(dynamics_cache.glob("dynamics-*.npz"))
    assert [f.name for f in files] == [f"dynamics-{first.key}.npz"]
    stamp = files[0].stat().st_mtime_ns
    again = load_or_collect(Physics.default("steel"), plan)
    assert files[0].stat().st_mtime_ns == stamp  # reused, not rewritten
    np.testing.assert_array_equal(again.pos, first.pos)
    glass = load_or_collect(Physics.default("glass"), plan)
    assert glass.key != first.key
    assert len(list(dynamics_cache.glob("dynamics-*.npz"))) == 2
    # A different ball rolls differently under the same commands.
    assert not np.allclose(glass.pos, first.pos)


def test_quads_hold_the_rolling_acceleration():
    samples = load_or_collect(Physics.default("steel"), SamplePlan(n_commands=N_COMMANDS))
    q = samples.quads()
    assert len(q) > 5000
    # A rolling ball accelerates at 5/7 g sin(tilt): about 7 m/s^2 per radian.
    ratio = np.nanmedian(q[:, :2] / np.where(np.abs(q[:, 2:]) > 0.02, q[:, 2:], np.nan), axis=0)
    np.testing.assert_allclose(ratio, 5 / 7 * 9.81, rtol=0.1)


@pytest.mark.parametrize("name", ["knn", "pid"])
def test_reaches_a_target_8cm_away(open_env, name):
    c = make_controller(name, env=open_env, n_commands=N_COMMANDS)
    rec = drive(open_env, c, start=(-0.02, 0.01), goal=(0.04, 0.063), stop_on_success=False)
    assert rec["success"] is not None
    assert rec["distance"][-50:].max() < 0.01  # and it stays there
    assert rec["hits"] == 0
