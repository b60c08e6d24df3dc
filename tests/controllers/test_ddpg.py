from pathlib import Path

import numpy as np
import pytest

from controllers import MissingCheckpoint, make_controller
from controllers.ddpg import DEFAULT_CHECKPOINT, ROOT
from rl import DDPG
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
