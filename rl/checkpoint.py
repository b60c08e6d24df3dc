"""Checkpoint integrity: a content checksum, the sizes a policy fits, and sealing old files.

Every checkpoint written by :meth:`rl.DDPG.save` carries ``checksum``: the SHA-256 of its
content (config, agent state and ``extra``), computed over the values themselves (tensor bytes,
dtypes and shapes, numbers, strings, container structure) rather than over the file, so it does
not depend on how torch lays out the zip archive. Every load verifies it: a file whose content
changed after it was written (flipped bytes, a cut-off copy, a hand-edited tensor) is refused
with a :class:`CheckpointError`, never loaded with other weights. A corruption that leaves the
content as written (in the archive's padding, say) loads exactly what was saved.

Files written before checksums existed (format version 1 without ``checksum``) still load,
with one warning per file; ``python -m experiments.checkpoint seal <file.pt>`` rewrites such a
file with its checksum (the same tensors and values, so the policy acts bitwise the same).
"""

from __future__ import annotations

import hashlib
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from maze.files import atomic_file
from rl.replay import CheckpointError

log = logging.getLogger(__name__)

__all__ = ["FORMAT", "FORMAT_VERSION", "LEGACY_VERSIONS", "REQUIRED_KEYS", "SHAPE_KEYS",
           "CheckpointError", "check_env_dims", "content_digest", "file_digest", "read_payload",
           "seal", "write_payload"]

FORMAT = "labyrinth-ddpg"
# 2: the file carries a content checksum; 1: written before checksums (legacy).
FORMAT_VERSION = 2
LEGACY_VERSIONS = (1,)
REQUIRED_KEYS = ("config", "agent", "extra")
# Config keys that fix the shapes of the networks: a checkpoint that differs in one is refused.
SHAPE_KEYS = ("obs_dim", "goal_dim", "action_dim", "hidden_sizes")

_warned_legacy: set[str] = set()


def content_digest(value: Any) -> str:
    """SHA-256 (hex) of a checkpoint's content: nested dicts, lists, tuples, tensors, arrays and
    plain values. Dict keys are sorted; a list and a tuple of the same items hash alike (torch
    keeps either through a save)."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


def _feed(h, value: Any) -> None:
    if isinstance(value, Mapping):
        h.update(b"{%d" % len(value))
        for key in sorted(value, key=lambda k: (type(k).__name__, str(k))):
            _feed(h, key)
            _feed(h, value[key])
        h.update(b"}")
    elif isinstance(value, list | tuple):
        h.update(b"[%d" % len(value))
        for item in value:
            _feed(h, item)
        h.update(b"]")
    elif isinstance(value, torch.Tensor):
        t = value.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{tuple(t.shape)}".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    elif isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"A{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    elif isinstance(value, bool | None):
        h.update(f"b{value}".encode())
    elif isinstance(value, int | np.integer):
        h.update(f"i{int(value)}".encode())
    elif isinstance(value, float | np.floating):
        f = float(value)
        h.update(f"f{f.hex() if math.isfinite(f) else repr(f)}".encode())
    elif isinstance(value, str):
        data = value.encode()
        h.update(b"s%d:" % len(data) + data)
    elif isinstance(value, bytes):
        h.update(b"y%d:" % len(value) + value)
    else:
        raise TypeError(f"checkpoint content of type {type(value).__name__} cannot be hashed")


def file_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes (the replay buffer beside ``last.pt``)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_payload(path: str | Path, payload: dict) -> None:
    """Writes a checkpoint ``payload`` (without ``checksum``) with its checksum, atomically
    (:func:`maze.files.atomic_file`: a kill at any moment leaves the old file or the new one)."""
    path = Path(path)
    body = {**payload, "version": FORMAT_VERSION}
    body["checksum"] = content_digest(body)
    with atomic_file(path, "wb") as f:
        torch.save(body, f)


def read_payload(path: str | Path) -> dict:
    """Reads and checks a checkpoint file written by :func:`write_payload`
    (:meth:`rl.DDPG.read_checkpoint`).

    Raises:
        FileNotFoundError: no such file.
        CheckpointError: not a readable checkpoint of this format, a checksum that does not
            match its content, or a missing ``config`` / ``agent`` / ``extra`` entry.
    """
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(f"checkpoint {path}: is a directory, not a .pt file")
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types on damaged archives and pickles
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"checkpoint {path}: not a readable checkpoint ({first})") from err
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path}: not a {FORMAT} checkpoint")
    version = payload.get("version")
    if version != FORMAT_VERSION and version not in LEGACY_VERSIONS:
        raise CheckpointError(
            f"checkpoint {path}: format version {version!r} is not {FORMAT_VERSION}")
    verify(path, payload, legacy_ok=version in LEGACY_VERSIONS)
    missing = [k for k in REQUIRED_KEYS if not isinstance(payload.get(k), dict)]
    if missing:
        raise CheckpointError(f"checkpoint {path}: no {' / '.join(missing)} entry (a DDPG "
                              f"checkpoint holds {', '.join(REQUIRED_KEYS)})")
    config = payload["config"]
    absent = [k for k in SHAPE_KEYS if k not in config]
    if absent:
        raise CheckpointError(f"checkpoint {path}: its config lacks {', '.join(absent)}")
    return payload


def verify(path: Path, payload: dict, legacy_ok: bool) -> None:
    """Checks the stored checksum of a loaded ``payload`` (see :func:`read_payload`).

    Raises:
        CheckpointError: the checksum is missing where it is required, or does not match.
    """
    stored = payload.get("checksum")
    if stored is None:
        if not legacy_ok:
            raise CheckpointError(f"checkpoint {path}: has no checksum (damaged, or not written "
                                  f"by rl.DDPG.save)")
        key = str(Path(path).resolve())
        if key not in _warned_legacy:
            _warned_legacy.add(key)
            log.warning("checkpoint %s has no checksum (written before checksums); loaded as a "
                        "legacy file. Seal it: python -m experiments.checkpoint seal %s",
                        path, path)
        return
    body = {k: v for k, v in payload.items() if k != "checksum"}
    try:
        actual = content_digest(body)
    except TypeError as err:
        raise CheckpointError(f"checkpoint {path}: damaged content ({err})") from err
    if not isinstance(stored, str) or stored != actual:
        raise CheckpointError(f"checkpoint {path}: checksum mismatch: the file is damaged or was "
                              f"changed after it was written (stored {str(stored)[:12]}..., "
                              f"content {actual[:12]}...)")


def check_env_dims(path: str | Path, config: Mapping, env, *, map_free_obs: int | None = None,
                   velocity_goal_ok: bool = False) -> None:
    """Refuses a checkpoint whose observation, goal or action size differs from ``env``'s.

    Args:
        path: the checkpoint (named in the message).
        config: its stored ``config`` (``obs_dim``, ``goal_dim``, ``action_dim``).
        env: a goal env with dict observations (wrapped or not).
        map_free_obs: the observation size without the env's map, when the env appends one; a
            policy of that size acts on the map-free part (its entries come first).
        velocity_goal_ok: accept a velocity-goal policy (goal size 4) on an env with position
            goals (size 2): a controller that makes the velocity part itself (``controllers.ddpg``).

    A checkpoint that records its observation layout (``config["obs_layout"]``: history,
    control period, extra blocks) must match the env's (``env.unwrapped.obs_layout``).

    Raises:
        CheckpointError: naming the file, the size and both shapes, or the layout's
            differences.
    """
    recorded = config.get("obs_layout")
    layout = getattr(getattr(env, "unwrapped", env), "obs_layout", None)
    if recorded is not None and layout is not None:
        from maze.observation import ObsLayout

        try:
            theirs = ObsLayout.from_dict(recorded)
        except ValueError as err:
            raise CheckpointError(f"checkpoint {path}: its observation layout is damaged "
                                  f"({err})") from err
        mine = layout
        if map_free_obs is not None and theirs.extras == () and any(
                n == "map" for n, _ in mine.extras):  # a map-free policy acts on the map-free part
            mine = type(mine)(mine.history, mine.dt, tuple(e for e in mine.extras
                                                           if e[0] != "map"))
        diff = theirs.differences(mine)
        if diff:
            raise CheckpointError(f"checkpoint {path}: the policy was trained on another "
                                  f"observation than the env's: {'; '.join(diff)}")
    space = env.observation_space
    env_sizes = {
        "obs_dim": ("observation", tuple(space["observation"].shape)),
        "goal_dim": ("desired_goal", tuple(space["desired_goal"].shape)),
        "action_dim": ("action", tuple(env.action_space.shape)),
    }
    for key, (name, shape) in env_sizes.items():
        theirs = config.get(key)
        if key == "obs_dim" and map_free_obs is not None and theirs == map_free_obs:
            continue
        if key == "goal_dim" and velocity_goal_ok and theirs == 4 and shape == (2,):
            continue
        if not isinstance(theirs, int) or (theirs,) != shape:
            raise CheckpointError(
                f"checkpoint {path}: {name} shape ({theirs},) does not match the env's {shape} "
                f"(the policy was trained on another {'goal' if key == 'goal_dim' else name} "
                f"layout)")


def seal(path: str | Path, out: str | Path | None = None) -> Path:
    """Rewrites a checkpoint with its checksum (the same content); returns the written path.

    A sealed file loads the same tensors and values as the original, so a policy acts
    bitwise the same. A file that already carries a checksum is verified and rewritten as is.
    """
    path = Path(path)
    payload = read_payload(path)
    body = {k: v for k, v in payload.items() if k != "checksum"}
    target = Path(out) if out is not None else path
    write_payload(target, body)
    return target
