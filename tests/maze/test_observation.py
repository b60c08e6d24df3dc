"""maze/observation.py: the observation layout, its one owner, and checkpoints that record it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from controllers.base import read_state
from maze.observation import ObsLayout
from rl import DDPG, CheckpointError
from rl.checkpoint import check_env_dims


def test_slices_cover_the_vector_in_order():
    lay = ObsLayout(4, 0.01, (("map", 6), ("rays", 3)))
    assert lay.core == 16 and lay.size == 25
    assert lay.slice("positions") == slice(0, 8) and lay.slice("tilts") == slice(8, 16)
    assert lay.slice("ball") == slice(6, 8) and lay.slice("map") == slice(16, 22)
    assert lay.slice("rays") == slice(22, 25)
    with pytest.raises(KeyError, match="no block 'patch'.*rays"):
        lay.slice("patch")


def test_positions_tilts_and_velocities_of_a_batch():
    lay = ObsLayout(3, 0.02)
    obs = np.zeros((2, lay.size))
    obs[:, :6] = [0.0, 0.0, 0.01, 0.0, 0.03, 0.0]  # x at 0, 1, 3 cm
    obs[:, 6:12] = np.arange(6) * 0.01
    assert lay.positions(obs).shape == (2, 3, 2)
    assert np.allclose(lay.velocities(obs)[0, :, 0], [0.5, 1.0])  # cm per 20 ms
    assert np.allclose(lay.tilts(obs)[1, -1], [0.04, 0.05])


def test_records_round_trip_and_name_their_differences():
    a = ObsLayout(4, 0.01, (("rays", 16),))
    assert ObsLayout.from_dict(a.as_dict()) == a
    b = ObsLayout(6, 0.02)
    diff = a.differences(b)
    assert any("history 4 vs 6" in d for d in diff)
    assert any("0.01 s vs 0.02 s" in d for d in diff)
    assert any("rays[16]" in d for d in diff)
    with pytest.raises(ValueError, match="history"):
        a.check_same(b)
    with pytest.raises(ValueError, match="unknown key"):
        ObsLayout.from_dict({"history": 4, "horizon": 3})
    with pytest.raises(ValueError, match="history must be an integer"):
        ObsLayout(1)
    with pytest.raises(ValueError, match="dt must be a positive"):
        ObsLayout(4, float("nan"))


def test_the_env_owns_its_layout():
    env = gym.make("Labyrinth-v0", maze="classic", include_map=True)
    lay = env.unwrapped.obs_layout
    assert lay.size == env.observation_space["observation"].shape[0]
    assert lay.extras[0][0] == "map" and lay.dt == env.unwrapped.dt
    obs, _ = env.reset(seed=0)
    s = read_state(obs["observation"], lay.dt, lay)
    assert np.allclose(s.pos, obs["achieved_goal"])
    assert np.allclose(lay.block(obs["observation"], "ball"), obs["achieved_goal"])
    env.close()


def test_a_checkpoint_of_another_observation_is_refused_by_name(tmp_path):
    env = gym.make("Labyrinth-v0", maze="classic")
    layout = env.unwrapped.obs_layout
    ok = DDPG(16, 2, 2, hidden_sizes=(8,), obs_layout=layout, rng=np.random.default_rng(0))
    ok.save(tmp_path / "ok.pt")
    config = DDPG.read_checkpoint(tmp_path / "ok.pt")["config"]
    assert config["obs_layout"] == layout.as_dict()
    check_env_dims(tmp_path / "ok.pt", config, env)  # the same layout: accepted
    other = DDPG(16, 2, 2, hidden_sizes=(8,), obs_layout=ObsLayout(4, 0.02),
                 rng=np.random.default_rng(0))
    other.save(tmp_path / "other.pt")
    config = DDPG.read_checkpoint(tmp_path / "other.pt")["config"]
    with pytest.raises(CheckpointError, match=r"other\.pt.*control period 0\.02 s vs 0\.01 s"):
        check_env_dims(tmp_path / "other.pt", config, env)
    rays = DDPG(16, 2, 2, hidden_sizes=(8,), obs_layout=ObsLayout(4, 0.01, (("rays", 0),)),
                rng=np.random.default_rng(0))
    rays.save(tmp_path / "rays.pt")
    config = DDPG.read_checkpoint(tmp_path / "rays.pt")["config"]
    with pytest.raises(CheckpointError, match="extra blocks rays"):
        check_env_dims(tmp_path / "rays.pt", config, env)
    env.close()


def test_relative_features_follow_the_layout():
    lay = ObsLayout(3, 0.02)
    agent = DDPG(12, 2, 2, hidden_sizes=(8,), features="relative", obs_layout=lay,
                 rng=np.random.default_rng(0))
    obs = np.zeros((1, 12))
    obs[0, :6] = [0.0, 0.0, 0.01, 0.0, 0.03, 0.0]
    f, g = agent.input_features(obs, np.array([[0.05, 0.0]]))
    assert f.shape == (1, 12)
    assert np.allclose(f[0, :2], [0.03, 0.0])  # the ball
    assert np.allclose(f[0, 2:6], [0.5, 0.0, 1.0, 0.0])  # velocities over the layout's dt
    assert np.allclose(g[0], [0.02, 0.0])
