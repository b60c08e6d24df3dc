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

:func:`read_scalars` reads a run's scalars back from its event files (a resumed training's too)
and :func:`plot` draws a training's curves from them (``python -m experiments.report_training``,
``python -m experiments.figures --tb``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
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


# ---------------------------------------------------------------------------- reading events
class NoEvents(FileNotFoundError):
    """A directory without TensorBoard event files."""


def read_scalars(run_dir: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """All scalars of the event files under ``run_dir``: ``tag -> (steps (N,), values (N,))``.

    Files are read in the order they were begun (their first event's time; a resumed run appends
    a second file); a step logged twice keeps its last value.

    Raises:
        NoEvents: no ``events.out.tfevents.*`` file under ``run_dir``.
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_dir = Path(run_dir)
    files = sorted(run_dir.rglob("events.out.tfevents.*"))
    if not files:
        raise NoEvents(f"{run_dir}: no TensorBoard event files (events.out.tfevents.*) in it; "
                       f"give the directory of a `python -m experiments.train` run")
    accs = []
    for path in files:
        acc = EventAccumulator(str(path), size_guidance={"scalars": 0})
        acc.Reload()
        try:
            first = acc.FirstEventTimestamp()
        except ValueError:  # a file without events
            first = float("inf")
        accs.append((first, str(path), acc))
    merged: dict[str, dict[int, float]] = {}
    # in the order they were begun (a name's counter may pass from 9 to 10 within a second)
    for _, _, acc in sorted(accs, key=lambda a: (a[0], a[1])):
        for tag in acc.Tags()["scalars"]:
            series = merged.setdefault(tag, {})
            for event in acc.Scalars(tag):
                series[int(event.step)] = float(event.value)
    return {tag: (np.array(sorted(s)), np.array([s[k] for k in sorted(s)]))
            for tag, s in merged.items()}


def plot(scalars: dict[str, tuple[np.ndarray, np.ndarray]], out_dir: str | Path,
         title: str = "") -> list[Path]:
    """Writes the PNGs of :data:`experiments.charts.TRAINING_PLOTS` whose tags are present
    (:func:`experiments.charts.training_curves`).

    Args:
        scalars: ``tag -> (steps (N,), values (N,))``, as :func:`read_scalars` returns them.
        out_dir: the folder of the PNGs (made when missing).
        title: a title over each figure.

    Returns:
        The paths of the PNGs written.
    """
    import matplotlib

    matplotlib.use("Agg")
    from experiments.charts import training_curves

    return training_curves(scalars, out_dir, title=title)
