"""TensorBoard runs named by what ran, with their hyperparameters in the HParams plugin.

A run's events go into ``<run dir>/tb/<name>/``, the name saying what ran, so it reads the same
whichever folder TensorBoard is pointed at (``make tensorboard`` over ``outputs/`` and
``multirun/``, or one run's ``tb/``):

- a run (``experiments.run``): ``<maze>-<planner|flat>-<controller>-s<seed>``, e.g.
  ``classic-convex-cmpc-s0`` (a layout file by its stem);
- a training (``experiments.train``): ``<task>-<rl>-s<seed>``, e.g. ``local_vel-ddpg_vel-s0``.

:func:`write_hparams` puts the config's values (flattened: ``controller.name``,
``sim.max_tilt_deg``, ``task.budget.n_epochs``, ...) and the run's headline figures into the
HParams plugin's table, so runs compare side by side in TensorBoard's HPARAMS tab.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

_UNSAFE = re.compile(r"[^A-Za-z0-9_.+=-]+")


def _part(value) -> str:
    return _UNSAFE.sub("_", str(value)).strip("_") or "none"


def _choice(cfg: DictConfig, group: str) -> str | None:
    """The option picked for a config group (``rl=ddpg_vel`` -> ``ddpg_vel``), when known."""
    from hydra.core.hydra_config import HydraConfig

    hydra = OmegaConf.select(cfg, f"hydra.runtime.choices.{group}", default=None)
    if hydra is None and HydraConfig.initialized():
        hydra = HydraConfig.get().runtime.choices.get(group)
    return None if hydra is None else str(hydra)


def run_name(cfg: DictConfig) -> str:
    """The TensorBoard run name of a ``run`` or ``train`` config (see the module docstring)."""
    seed = cfg.get("seed")
    tail = f"s{_part(seed)}"
    if cfg.get("task") is not None:
        rl = _choice(cfg, "rl") or "rl"
        return "-".join([_part(cfg.task.get("name")), _part(rl), tail])
    path = OmegaConf.select(cfg, "maze.path", default=None)
    maze = Path(str(path)).stem if path not in (None, "", "???") else cfg.maze.get("name")
    planner = cfg.planner.get("name") if cfg.get("planner") is not None else "flat"
    return "-".join([_part(maze), _part(planner), _part(cfg.controller.get("name")), tail])


def hparams(cfg: DictConfig, skip: tuple[str, ...] = ("hydra",)) -> dict:
    """The config flattened to ``{"a.b": value}`` with values the HParams plugin takes (bool,
    int, float, str; lists and None as text)."""
    plain = OmegaConf.to_container(cfg, resolve=False)
    out: dict = {}

    def walk(prefix: str, node) -> None:
        if isinstance(node, Mapping):
            for k, v in node.items():
                if prefix or k not in skip:
                    walk(f"{prefix}{k}.", v)
            return
        key = prefix[:-1]
        if isinstance(node, bool | int | str):
            out[key] = node
        elif isinstance(node, float):
            out[key] = node if math.isfinite(node) else str(node)
        else:
            out[key] = str(node)

    walk("", plain)
    return out


def write_hparams(log_dir: str | Path, params: dict, metrics: dict) -> None:
    """Writes one HParams session into ``log_dir`` (beside the run's scalars): ``params``
    (:func:`hparams`) and ``metrics`` (finite numbers; others are left out), each metric
    under ``hparams/<key>``."""
    from torch.utils.tensorboard import SummaryWriter
    from torch.utils.tensorboard.summary import hparams as hparams_summary

    values = {f"hparams/{k}": float(v) for k, v in metrics.items()
              if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)}
    exp, start, end = hparams_summary(params, values)
    with SummaryWriter(str(log_dir), filename_suffix=".hparams") as writer:
        fw = writer._get_file_writer()
        for summary in (exp, start, end):
            fw.add_summary(summary)
        for k, v in values.items():
            writer.add_scalar(k, v, 0)
