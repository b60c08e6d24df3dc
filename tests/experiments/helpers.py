"""Checks shared by the training tests."""

from pathlib import Path

import torch

from rl import DDPG


def assert_same_actor(a: Path, b: Path) -> None:
    """The actors of two checkpoint files have bitwise the same weights."""
    first, second = DDPG.from_checkpoint(a), DDPG.from_checkpoint(b)
    for p, q in zip(first.actor.parameters(), second.actor.parameters(), strict=True):
        assert torch.equal(p, q)
