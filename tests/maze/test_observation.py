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


# ------------------------------------------------------------------ local geometry (Sensing)
from maze import Maze  # noqa: E402
from maze.observation import Sensing, ray_distances  # noqa: E402

R = 0.00635  # the steel ball's radius


def hand_board() -> Maze:
    """A 0.2 x 0.1 m board: one wall block right of the centre, one hole left of it."""
    return Maze.from_geometry(size=(0.2, 0.1), walls=[(0.0, -0.05, 0.01, 0.0)],
                              holes=[(-0.05, 0.0, 0.0075)], start=(-0.08, -0.03),
                              goal=(0.08, 0.03))


def test_rays_are_exact_on_a_hand_made_board():
    g = hand_board().geometry
    s = Sensing(rays=8, ray_range=0.2)
    walls, holes = ray_distances(g, (-0.02, -0.02), s.directions(), R)
    # +x: the wall's left face at x = 0, less the ball's radius; +y / -x / -y: the frame.
    np.testing.assert_allclose(walls[[0, 2, 4, 6]], [0.02 - R, 0.07 - R, 0.08 - R, 0.03 - R],
                               atol=1e-12)
    # 45 degrees up-right, towards the wall's top-left corner (0, 0): the centre reaches
    # (-R, -R) first, where the ball touches the wall's left face (its top is at y = 0).
    np.testing.assert_allclose(walls[1], (0.02 - R) * np.sqrt(2), atol=1e-12)
    # 135 degrees up-left: the hole at (-0.05, 0) with radius 7.5 mm; the line from (-0.02,
    # -0.02) along (-1, 1)/sqrt(2) passes (-0.04, 0) at distance 0.02 sqrt(2): the chord enters
    # the disc where |p - c| = 7.5 mm.
    u = np.array([-1.0, 1.0]) / np.sqrt(2)
    f = np.array([-0.02, -0.02]) - np.array([-0.05, 0.0])
    b = f @ u
    t = -b - np.sqrt(b * b - (f @ f - 0.0075 ** 2))
    np.testing.assert_allclose(holes[3], t, atol=1e-12)
    assert np.isinf(holes[[0, 1, 2, 4, 5, 6, 7]]).all()
    feats = s.features(g, (-0.02, -0.02))
    assert feats.shape == (16,) and feats.max() <= 0.2
    assert feats[8:].tolist().count(0.2) == 7  # the misses are capped at the range


def test_rays_agree_with_shapely_at_random_points():
    import shapely

    m = Maze.named("wooden") if "wooden" in Maze.names() else hand_board()
    g = m.geometry
    s = Sensing(rays=16, ray_range=1.0)
    rng = np.random.default_rng(0)
    pts = g.sample_fits(rng, 5, R + 1e-3, 1e-3)
    grown = shapely.union_all([shapely.box(*w).buffer(R, quad_segs=256)
                               for w in np.concatenate([g.walls, g.frame()])])
    discs = shapely.union_all([shapely.Point(x, y).buffer(r, quad_segs=256)
                               for x, y, r in g.holes]) if len(g.holes) else None
    for p in pts:
        walls, holes = ray_distances(g, p, s.directions(), R)
        for k, u in enumerate(s.directions()):
            ray = shapely.LineString([p, p + u])
            hit = shapely.intersection(ray, grown)
            want = shapely.Point(p).distance(hit) if not hit.is_empty else np.inf
            assert walls[k] == pytest.approx(min(want, np.inf), abs=2e-6)  # polygonised arcs
            if discs is not None:
                hit = shapely.intersection(ray, discs)
                want = shapely.Point(p).distance(hit) if not hit.is_empty else np.inf
                assert holes[k] == pytest.approx(want, abs=2e-6) or (np.isinf(want)
                                                                      and holes[k] > 1.0)


def test_the_patch_marks_walls_and_holes_at_its_cell_centres():
    g = hand_board().geometry
    s = Sensing(patch=5, patch_cell=0.01)
    walls, holes = s.features(g, (-0.05, 0.0)).reshape(2, 5, 5)
    assert holes[2, 2] == 1 and holes.sum() == 1  # only the centre is over the 7.5 mm hole
    assert walls.sum() == 0
    walls, _ = s.features(g, (0.02, 0.02)).reshape(2, 5, 5)
    # cells at x = 0 .. 0.04, y = 0.04 .. 0 (rows top down): only (0, 0) and (0.01, 0) lie on
    # the wall block's top edge (distance 0 < R); every other centre is at least 1 cm from it
    # and from the frame.
    expect = np.zeros((5, 5))
    expect[4, 0] = expect[4, 1] = 1
    np.testing.assert_array_equal(walls, expect)


def test_the_env_appends_the_sensing_blocks_and_names_them():
    m = hand_board()
    env = gym.make("Labyrinth-v0", maze=m, sensing={"rays": 8, "ray_range": 0.05})
    obs, _ = env.reset(seed=0, options={"start": (-0.02, -0.02), "goal": (0.08, 0.03)})
    lay = env.unwrapped.obs_layout
    assert [n for n, _ in lay.extras] == ["wall_rays(50mm)", "hole_rays(50mm)"]
    assert obs["observation"].shape == (16 + 16,)
    ball = obs["observation"][lay.slice("ball")]
    np.testing.assert_allclose(lay.block(obs["observation"], "wall_rays(50mm)"),
                               Sensing(rays=8).features(m.geometry, ball)[:8], atol=1e-6)
    assert Sensing.from_layout(lay) == Sensing(rays=8, ray_range=0.05)
    env.close()
    with pytest.raises(ValueError, match="sensing: unknown key"):
        gym.make("Labyrinth-v0", maze=m, sensing={"ray": 8})
    with pytest.raises(ValueError, match="patch must be odd"):
        Sensing(patch=4)


def test_a_policy_with_another_ray_count_or_range_is_refused_by_name(tmp_path):
    m = hand_board()
    trained = gym.make("Labyrinth-v0", maze=m, sensing={"rays": 16})
    lay = trained.unwrapped.obs_layout
    path = tmp_path / "rays.pt"
    DDPG(lay.size, 2, 2, hidden_sizes=(8,), obs_layout=lay, rng=np.random.default_rng(0)
         ).save(path)
    cfg = DDPG.read_checkpoint(path)["config"]
    check_env_dims(path, cfg, trained)  # its own env fits
    for other, words in (({"rays": 8}, r"wall_rays\(50mm\)\[16\].*vs.*wall_rays\(50mm\)\[8\]"),
                         ({"rays": 16, "ray_range": 0.03}, r"wall_rays\(30mm\)"),
                         (None, r"vs none")):
        env = gym.make("Labyrinth-v0", maze=m, sensing=other)
        with pytest.raises(CheckpointError, match=words):
            check_env_dims(path, cfg, env)
        env.close()
    trained.close()
