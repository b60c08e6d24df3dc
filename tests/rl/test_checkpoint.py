"""Checkpoint integrity (rl/checkpoint.py): checksums on every load, sizes, legacy files."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers.ddpg import DEFAULT_CHECKPOINT, ROOT
from rl import DDPG, CheckpointError
from rl.checkpoint import check_env_dims, content_digest, seal
from rl.ddpg import FORMAT, FORMAT_VERSION

SHIPPED = ROOT / DEFAULT_CHECKPOINT


def small_agent(obs_dim: int = 16, seed: int = 0) -> DDPG:
    return DDPG(obs_dim, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(seed))


def same_content(a: dict, b: dict) -> bool:
    strip = lambda d: {k: v for k, v in d.items() if k != "checksum"}  # noqa: E731
    return content_digest(strip(a)) == content_digest(strip(b))


def test_every_save_carries_a_checksum_of_its_content(tmp_path):
    small_agent().save(tmp_path / "a.pt", extra={"epoch": 3})
    payload = torch.load(tmp_path / "a.pt", weights_only=True)
    assert payload["version"] == FORMAT_VERSION == 2
    body = {k: v for k, v in payload.items() if k != "checksum"}
    assert payload["checksum"] == content_digest(body)
    assert DDPG.read_checkpoint(tmp_path / "a.pt")["extra"] == {"epoch": 3}


def test_a_changed_weight_is_refused_on_every_load_path(tmp_path):
    path = tmp_path / "a.pt"
    small_agent().save(path)
    payload = torch.load(path, weights_only=True)
    payload["agent"]["actor"]["net.0.weight"][0, 0] += 1e-3  # one weight, checksum kept
    torch.save(payload, path)
    for load in (DDPG.read_checkpoint, lambda p: small_agent().load(p), DDPG.from_checkpoint):
        with pytest.raises(CheckpointError, match=f"checkpoint {path}: checksum mismatch"):
            load(path)


def test_two_hundred_flipped_bytes_are_refused(tmp_path):
    path = tmp_path / "a.pt"
    small_agent().save(path)
    raw = bytearray(path.read_bytes())
    rng = np.random.default_rng(0)
    for p in rng.choice(len(raw), size=200, replace=False):
        raw[p] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match=str(path)):
        DDPG.from_checkpoint(path)


@settings(max_examples=60)
@given(flips=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)),
                      min_size=1, max_size=40),
       cut=st.one_of(st.none(), st.floats(0, 1, exclude_max=True)))
def test_random_corruptions_are_refused_or_load_the_saved_content(tmp_path_factory, flips, cut):
    folder = tmp_path_factory.mktemp("ckpt")
    path = folder / "a.pt"
    small_agent().save(path)
    original = DDPG.read_checkpoint(path)
    raw = bytearray(path.read_bytes())
    for where, byte in flips:
        raw[int(where * len(raw))] = byte
    if cut is not None:
        raw = raw[: int(cut * len(raw))]
    path.write_bytes(bytes(raw))
    try:
        loaded = DDPG.read_checkpoint(path)
    except CheckpointError as err:
        assert str(path) in str(err) and "\n" not in str(err)
        return
    assert same_content(loaded, original)  # never other weights


def test_a_checkpoint_without_config_is_refused_in_one_line(tmp_path):
    path = tmp_path / "noconfig.pt"
    payload = {"format": FORMAT, "version": FORMAT_VERSION, "agent": {}, "extra": {}}
    DDPG.write_payload(path, payload)  # a valid checksum, but no config
    with pytest.raises(CheckpointError) as err:
        DDPG.from_checkpoint(path)
    assert str(err.value) == (f"checkpoint {path}: no config entry (a DDPG checkpoint holds "
                              f"config, agent, extra)")


def test_legacy_file_loads_with_one_warning_and_seals_to_the_same_policy(tmp_path, caplog):
    agent = small_agent(seed=3)
    legacy = tmp_path / "legacy.pt"
    torch.save({"format": FORMAT, "version": 1, "config": agent.config(),
                "agent": agent.state_dict(), "extra": {"action_repeat": 5}}, legacy)
    with caplog.at_level(logging.WARNING, logger="rl.checkpoint"):
        a = DDPG.from_checkpoint(legacy)
        DDPG.read_checkpoint(legacy)
    warnings = [r for r in caplog.records if "no checksum" in r.getMessage()]
    assert len(warnings) == 1 and "python -m experiments.checkpoint seal" in warnings[0].message
    sealed = seal(legacy, tmp_path / "sealed.pt")
    assert "checksum" in torch.load(sealed, weights_only=True)
    b = DDPG.from_checkpoint(sealed)
    for p, q in zip(a.actor.state_dict().values(), b.actor.state_dict().values(), strict=True):
        assert torch.equal(p, q)
    obs = np.random.default_rng(1).normal(0, 0.05, size=(6, 16)).astype(np.float32)
    goal = np.zeros((6, 2), np.float32)
    np.testing.assert_array_equal(a.act(obs, goal, True), b.act(obs, goal, True))
    assert DDPG.read_checkpoint(sealed)["extra"] == {"action_repeat": 5}


def test_a_legacy_version_with_a_checksum_is_still_verified(tmp_path):
    path = tmp_path / "a.pt"
    small_agent().save(path)
    payload = torch.load(path, weights_only=True)
    payload["version"] = 1  # content changed (the version), checksum kept
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="checksum mismatch"):
        DDPG.read_checkpoint(path)


def test_the_shipped_policy_is_sealed():
    if not SHIPPED.is_file():
        pytest.skip(f"no shipped policy at {SHIPPED}")
    payload = DDPG.read_checkpoint(SHIPPED)
    assert payload["version"] == FORMAT_VERSION and "checksum" in payload


def test_sizes_that_differ_from_the_env_are_named_with_both_shapes(tmp_path):
    import gymnasium as gym

    import maze  # noqa: F401

    env = gym.make("LabyrinthLocal-v0", maze="open")
    try:
        check_env_dims("p.pt", {"obs_dim": 16, "goal_dim": 2, "action_dim": 2}, env)
        with pytest.raises(CheckpointError,
                           match=r"checkpoint p.pt: observation shape \(8,\) does not match "
                                 r"the env's \(16,\)"):
            check_env_dims("p.pt", {"obs_dim": 8, "goal_dim": 2, "action_dim": 2}, env)
        with pytest.raises(CheckpointError, match=r"desired_goal shape \(4,\).*\(2,\)"):
            check_env_dims("p.pt", {"obs_dim": 16, "goal_dim": 4, "action_dim": 2}, env)
    finally:
        env.close()
