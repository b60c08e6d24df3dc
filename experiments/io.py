"""Results that appear complete or not at all, in folders that never collide.

The entry points (``run``, ``train``, ``plan``, ``report``) and the evaluation library write their
results through these helpers, over the atomic writes of :mod:`maze.files` (temporary name in
the same folder, ``fsync``, ``os.replace``):

- :func:`write_json`, :func:`write_text`, :func:`save_figure`: one result file each;
- :func:`write_error`: ``error.txt`` of a failed run (its cause first, then the traceback), and
  :func:`discard` to take away the results a failed run had already put in place, so that
  ``experiments.report`` counts the run as failed and never as a success;
- run folder names (Hydra resolvers, registered on import): ``${lab.run_name:}`` is what ran
  (``classic-convex-cmpc-s0`` for ``experiments.run``; ``local-ddpg-s0`` for
  ``experiments.train``) and ``${lab.unique:}`` a suffix unique to the process (its pid), so that
  two runs started in the same second get separate folders; ``configs/run.yaml`` puts a run under
  ``outputs/run/<run name>/<time>-<pid>``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import re
import traceback
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from maze.files import atomic_file, atomic_write, remove_stale_temps

log = logging.getLogger(__name__)

__all__ = ["ERROR_FILE", "atomic_file", "atomic_write", "check_writable", "discard",
           "json_default", "remove_stale_temps", "run_name", "save_figure", "write_error",
           "write_json", "write_text"]

ERROR_FILE = "error.txt"


# ---------------------------------------------------------------------------- result files
def json_default(value: Any) -> Any:
    """JSON for numpy scalars and arrays (as numbers and lists), non-finite floats (null) and
    anything else (its text)."""
    if isinstance(value, np.generic):
        value = value.item()
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return str(value)


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats as None (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def write_json(path: str | Path, data: Any) -> Path:
    """Writes ``data`` as indented JSON (NaN as null), atomically; returns ``path``."""
    text = json.dumps(_finite(data), indent=2, default=json_default, allow_nan=False)
    return atomic_write(path, text + "\n")


def write_text(path: str | Path, text: str) -> Path:
    """Writes ``text`` atomically; returns ``path``."""
    return atomic_write(path, text)


def save_figure(fig, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig`` into ``path`` atomically (the format from the suffix); returns ``path``."""
    path = Path(path)
    with atomic_file(path, "wb") as f:
        fig.savefig(f, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path


# ---------------------------------------------------------------------------- failures
def write_error(folder: str | Path, exc: BaseException) -> Path | None:
    """``<folder>/error.txt``: the exception's one-line cause, a blank line, the traceback.

    Returns the file, or None when it could not be written (a full disk; logged).
    """
    folder = Path(folder)
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return write_text(folder / ERROR_FILE, f"{type(exc).__name__}: {exc}\n\n{text}")
    except OSError as err:
        log.error("could not write %s (%s); the run failed with %s: %s", folder / ERROR_FILE,
                  err, type(exc).__name__, exc)
        return None


def discard(paths: Iterable[str | Path]) -> None:
    """Removes result files a failed run had already put in place (missing ones are fine)."""
    for p in paths:
        with contextlib.suppress(FileNotFoundError):
            Path(p).unlink()


def check_writable(path: str | Path, what: str) -> Path:
    """Refuses, before any work, a file path whose folder cannot be created or written.

    Args:
        path: the file a run will write at its end.
        what: the option that named it, for the message (``export``).

    Raises:
        PermissionError / OSError: naming the option and the folder.
    """
    path = Path(path)
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".{path.name}.{os.getpid()}.probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise type(err)(err.errno, f"{what}={path}: cannot write into {folder} "
                                   f"({err.strerror or err})") from err
    if path.is_dir():
        raise IsADirectoryError(f"{what}={path}: is a folder, not a file")
    return path


# ---------------------------------------------------------------------------- folder names
_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]+")


def _part(value: Any) -> str:
    text = _UNSAFE.sub("_", str(value)).strip("._")
    return text or "none"


def _select(cfg: DictConfig, key: str) -> Any:
    try:
        return OmegaConf.select(cfg, key, default=None, throw_on_missing=False)
    except Exception:  # an interpolation that cannot be resolved yet
        return None


def run_name(cfg: DictConfig) -> str:
    """What a run is, as a folder name: ``<maze>-<planner|flat>-<controller>-s<seed>`` for a
    ``run`` config, ``<task>-<rl>-s<seed>`` for a ``train`` config (a layout file by its stem)."""
    seed = _select(cfg, "seed")
    tail = f"s{_part(seed)}" if seed is not None else "s-none"
    if _select(cfg, "task") is not None:
        return "-".join([_part(_select(cfg, "task.name")),
                         _part(_select(cfg, "hydra.runtime.choices.rl") or "rl"), tail])
    path = _select(cfg, "maze.path")
    maze = Path(str(path)).stem if path not in (None, "", "???") else _select(cfg, "maze.name")
    planner = _select(cfg, "planner.name") if _select(cfg, "planner") is not None else "flat"
    return "-".join([_part(maze), _part(planner), _part(_select(cfg, "controller.name")), tail])


def _register_resolvers() -> None:
    if not OmegaConf.has_resolver("lab.run_name"):
        # Not cached: a sweep's job configs start from the launching config's cache.
        OmegaConf.register_new_resolver("lab.run_name", lambda *, _root_: run_name(_root_))
    if not OmegaConf.has_resolver("lab.unique"):
        # Cached per config: a sweep's jobs (copies of the launching config) share the value.
        OmegaConf.register_new_resolver("lab.unique", lambda: str(os.getpid()), use_cache=True)


_register_resolvers()
