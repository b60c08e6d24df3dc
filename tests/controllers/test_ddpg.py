from pathlib import Path

import numpy as np
import pytest

from controllers import MissingCheckpoint, make_controller
from controllers.ddpg import DEFAULT_CHECKPOINT, ROOT
from rl import DDPG, CheckpointError
from tests.controllers.helpers import drive

SHIPPED = ROOT / DEFAULT_CHECKPOINT


def tiny_policy(path: Path, repeat: int | None) -> DDPG:
    agent = DDPG(16, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0))
    agent.save(path, extra={} if repeat is None else {"action_repeat": repeat})
    return agent


def test_missing_checkpoint_says_how_to_train_one(tmp_path):
    with pytest.raises(MissingCheckpoint, match="python -m experiments.train task=local"):
        make_controller("ddpg", checkpoint=str(tmp_path / "none.pt"))


def test_holds_each_action_for_the_checkpoints_repeat(tmp_path, open_env):
    agent = tiny_policy(tmp_path / "p.pt", repeat=3)
    c = make_controller("ddpg", env=open_env, checkpoint=str(tmp_path / "p.pt"))
    assert c.action_repeat == 3
    obs, _ = open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.05, 0.0)})
    c.reset(obs)
    target = np.array([0.05, 0.0])
    actions, expected = [], []
    for _ in range(7):
        expected.append(agent.act(obs["observation"], target.astype(np.float32), True))
        actions.append(c.act(obs, target))
        obs, *_ = open_env.step(actions[-1])
    for t in range(7):  # chosen afresh at steps 0, 3, 6 and held in between
        np.testing.assert_array_equal(actions[t], expected[t - t % 3])
    assert not np.array_equal(actions[0], actions[3])
    # A new target is acted on at once, without waiting for the hold to end.
    new = np.array([0.0, 0.05])
    np.testing.assert_array_equal(
        c.act(obs, new), agent.act(obs["observation"], new.astype(np.float32), True))


def test_repeat_defaults_to_one_and_can_be_set(tmp_path, open_env):
    tiny_policy(tmp_path / "p.pt", repeat=None)
    assert make_controller("ddpg", env=open_env, checkpoint=str(tmp_path / "p.pt")).action_repeat \
        == 1
    c = make_controller("ddpg", env=open_env, checkpoint=str(tmp_path / "p.pt"), action_repeat=4)
    assert c.action_repeat == 4
    with pytest.raises(ValueError, match="action_repeat"):
        make_controller("ddpg", env=open_env, checkpoint=str(tmp_path / "p.pt"), action_repeat=0)


def test_default_checkpoint_is_found_from_another_directory(tmp_path, monkeypatch, open_env):
    if not SHIPPED.is_file():
        pytest.skip(f"no trained policy at {SHIPPED} (python -m experiments.train task=local)")
    monkeypatch.chdir(tmp_path)
    assert make_controller("ddpg", env=open_env).checkpoint == SHIPPED


@pytest.mark.parametrize("goal", [(0.08, 0.0), (0.0, -0.06), (-0.04, 0.04)])
def test_shipped_policy_reaches_a_target_in_sight(open_env, goal):
    if not SHIPPED.is_file():
        pytest.skip(f"no trained policy at {SHIPPED} (python -m experiments.train task=local)")
    c = make_controller("ddpg", env=open_env, checkpoint=str(SHIPPED))
    rec = drive(open_env, c, start=(0.0, 0.0), goal=goal, steps=150)
    assert rec["success"] is not None, f"closest approach {rec['distance'].min():.3f} m"


def test_missing_checkpoint_names_a_command_that_writes_it_and_the_override(tmp_path):
    with pytest.raises(MissingCheckpoint) as err:
        make_controller("ddpg", checkpoint=str(tmp_path / "none.pt"))
    text = str(err.value)
    assert ("`python -m experiments.train task=track_follow rl=ddpg_follow +variant=rays_residual "
            "task.residual.scale=0.25 task.budget.n_epochs=5 "
            "export=checkpoints/ddpg_track_follow_residual.pt`") in text
    assert ("`python -m experiments.train task=local_vel rl=ddpg_vel "
            "export=checkpoints/ddpg_local_vel.pt`") in text
    assert "controller.checkpoint=<file.pt>" in text


def test_a_policy_of_another_observation_size_is_refused(tmp_path, open_env):
    path = tmp_path / "p8.pt"
    DDPG(8, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0)).save(path)
    with pytest.raises(CheckpointError) as err:
        make_controller("ddpg", env=open_env, checkpoint=str(path))
    assert str(path) in str(err.value) and "(8,)" in str(err.value) and "(16,)" in str(err.value)
    # Without the env the first action is refused (never a silent cut or pad).
    c = make_controller("ddpg", checkpoint=str(path))
    obs, _ = open_env.reset(seed=0)
    c.reset(obs)
    with pytest.raises(CheckpointError, match=r"\(8,\) does not match the env's \(16,\)"):
        c.act(obs, np.zeros(2))


def test_a_map_policy_is_refused_on_another_map_and_a_map_free_one_is_accepted(tmp_path):
    import gymnasium as gym

    classic = gym.make("LabyrinthLocal-v0", maze="classic", include_map=True)
    large = gym.make("LabyrinthLocal-v0", maze="large", include_map=True)
    try:
        n = classic.observation_space["observation"].shape[0]
        map_policy = tmp_path / "map.pt"
        DDPG(n, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0)).save(map_policy)
        make_controller("ddpg", env=classic, checkpoint=str(map_policy))
        with pytest.raises(CheckpointError, match=f"observation shape \\({n},\\)"):
            make_controller("ddpg", env=large, checkpoint=str(map_policy))
        plain = tmp_path / "plain.pt"
        agent = tiny_policy(plain, repeat=1)
        c = make_controller("ddpg", env=large, checkpoint=str(plain))
        obs, _ = large.reset(seed=0)
        c.reset(obs)
        np.testing.assert_array_equal(
            c.act(obs, np.zeros(2)),
            agent.act(obs["observation"][:16], np.zeros(2, np.float32), True))
    finally:
        classic.close()
        large.close()


def test_a_damaged_policy_file_is_refused(tmp_path, open_env):
    path = tmp_path / "p.pt"
    tiny_policy(path, repeat=1)
    raw = bytearray(path.read_bytes())
    for p in np.random.default_rng(0).choice(len(raw), size=200, replace=False):
        raw[p] ^= 0x5A
    path.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match=str(path)):
        make_controller("ddpg", env=open_env, checkpoint=str(path))


def test_a_sensing_policy_computes_its_rays_on_an_env_without_them(tmp_path):
    """A policy trained with rays acts behind a planner on a plain env: the controller computes
    the rays itself (the same numbers the env gives), and refuses another ray count by name."""
    import gymnasium as gym

    from maze import Maze

    m = Maze.from_geometry(size=(0.2, 0.1), walls=[(0.0, -0.05, 0.01, 0.0)],
                           holes=[(-0.05, 0.0, 0.0075)], start=(-0.08, -0.03), goal=(0.08, 0.03))
    sensed = gym.make("Labyrinth-v0", maze=m, sensing={"rays": 8})
    lay = sensed.unwrapped.obs_layout
    path = tmp_path / "rays.pt"
    DDPG(lay.size, 4, 2, hidden_sizes=(8,), obs_layout=lay, features="relative",
         rng=np.random.default_rng(0)).save(path, extra={"action_repeat": 1})
    plain = gym.make("Labyrinth-v0", maze=m)
    c = make_controller("ddpg", env=plain, checkpoint=str(path))
    options = {"start": (-0.02, -0.02), "goal": (0.08, 0.03)}
    obs_plain, _ = plain.reset(seed=0, options=options)
    obs_sensed, _ = sensed.reset(seed=0, options=options)
    np.testing.assert_allclose(c.policy_observation(obs_plain), obs_sensed["observation"],
                               atol=1e-6)
    c.reset(obs_plain)
    a = c.act(obs_plain, np.array([0.05, 0.03]))
    assert a.shape == (2,) and np.isfinite(a).all()
    other = gym.make("Labyrinth-v0", maze=m, sensing={"rays": 16})
    with pytest.raises(CheckpointError, match=r"wall_rays\(50mm\)\[8\].*vs.*\[16\]"):
        make_controller("ddpg", env=other, checkpoint=str(path))
    for e in (sensed, plain, other):
        e.close()


def test_a_tracking_policy_gets_the_reference_two_steps_on_and_its_boost(tmp_path, open_env):
    """A checkpoint that records a tracking goal (extra["goal"]) is handed the reference's point
    ``ahead_steps`` on with its velocity (no lead, no slow approach), and its follower starts
    the reference ``boost`` faster than the ball; a policy without one keeps the lead goal."""
    from controllers.cmpc import Reference
    from controllers.ddpg import DEFAULT_LEAD, ahead_goal

    agent = DDPG(16, 4, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0))
    path = tmp_path / "track.pt"
    agent.save(path, extra={"action_repeat": 2, "goal": {"ahead_steps": 2, "boost": 0.03}})
    c = make_controller("ddpg", env=open_env, checkpoint=str(path))
    assert (c.ahead_steps, c.reference_boost) == (2, 0.03)
    obs, _ = open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.05, 0.0)})
    c.reset(obs)
    xs = 0.004 * np.arange(1, 31)
    ref = Reference(np.stack([xs, np.zeros(30)], axis=1),
                    np.tile([0.4, 0.0], (30, 1)) * np.arange(1, 31)[:, None] / 30)
    np.testing.assert_allclose(c.goal(obs, np.array([0.05, 0.0]), reference=ref),
                               ahead_goal(ref, 2), atol=1e-6)
    np.testing.assert_allclose(ahead_goal(ref, 2), [0.008, 0.0, 0.4 * 2 / 30, 0.0])
    four = tmp_path / "lead.pt"
    DDPG(16, 4, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0)).save(
        four, extra={"action_repeat": 1})
    lead = make_controller("ddpg", env=open_env, checkpoint=str(four))
    assert lead.ahead_steps is None and lead.reference_boost == 0.0
    lead.reset(obs)
    g = lead.goal(obs, np.array([0.05, 0.0]), reference=ref)
    assert g[0] == pytest.approx(float(xs[np.argmax(xs >= DEFAULT_LEAD)]))
    with pytest.raises(ValueError, match="ahead_steps must be a positive integer"):
        make_controller("ddpg", env=open_env, checkpoint=str(four), ahead_steps=0)


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "checkpoints").glob("*.pt")))
def test_every_shipped_policy_loads_and_acts(name, open_env):
    c = make_controller("ddpg", env=open_env, checkpoint=f"checkpoints/{name}")
    obs, _ = open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.05, 0.02)})
    c.reset(obs)
    a = c.act(obs, np.array([0.05, 0.02]))
    assert a.shape == (2,) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
    if name == "ddpg_track_follow_residual.pt":  # tracks the follower's reference, over cmpc
        assert (c.ahead_steps, c.reference_boost, c.action_repeat) == (2, 0.03, 2)
        assert c.base is not None and c.residual_scale == 0.25
