"""Shippable copies of trained policies.

:func:`export_policy` turns a training checkpoint (``best.pt``: networks, target networks,
normalisers, optimiser moments, training progress) into a small file that a controller loads:
the optimiser moments are reset to a fresh optimiser's, so the file is about half the size, and
its ``extra`` records the action repeat the policy was trained with.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from maze.files import atomic_write
from rl.ddpg import DDPG

__all__ = ["export_policy", "json_default"]


def export_policy(best: Path, path: Path, info: dict[str, Any], action_repeat: int = 1,
                  residual: dict | None = None, goal: dict | None = None) -> Path:
    """Writes a shippable copy of checkpoint ``best`` to ``path`` and ``info`` to ``.json``.

    The copy keeps networks, target networks and normalisers and drops the optimiser moments, so
    it is about half the size; it loads with ``rl.DDPG.from_checkpoint``. Its ``extra`` records
    ``action_repeat`` (env steps per action), which the ``ddpg`` controller follows, and for a
    residual policy ``residual`` (``{"base", "scale", "params"}``: :mod:`rl.residual`), for a
    policy that tracks the follower's reference ``goal`` (``{"ahead_steps": n}``:
    :mod:`rl.tracking`).

    Raises:
        rl.CheckpointError: ``best`` is damaged (its checksum is verified) or not a checkpoint.
    """
    agent = DDPG.from_checkpoint(best, rng=np.random.default_rng(0))
    fresh = DDPG(**agent.config(), rng=np.random.default_rng(0))
    state = agent.state_dict()
    state["actor_optim"] = fresh.actor_optim.state_dict()
    state["critic_optim"] = fresh.critic_optim.state_dict()
    fresh.load_state_dict(state)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    final = info.get("final_evaluation") or {}
    # The description first, then the policy (each atomic): a policy file always has its .json.
    atomic_write(path.with_suffix(".json"),
                 json.dumps(info, indent=2, default=json_default) + "\n")
    fresh.save(path, extra={"source": str(best), "action_repeat": int(action_repeat),
                            "final_success_rate": final.get("success_rate"),
                            **({"residual": dict(residual)} if residual else {}),
                            **({"goal": dict(goal)} if goal else {})})
    return path


def json_default(value):
    """``json.dumps`` fallback for numpy values, tuples and paths."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray | tuple):
        return list(value)
    return str(value)
