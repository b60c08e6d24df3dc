"""Hydra callbacks of the entry points.

- :class:`RecordFailure` writes ``error.txt`` (exception and traceback) into the run directory of
  a job that raised, so that ``python -m experiments.report`` can say why a sweep point has no
  ``metrics.json``. Hydra itself keeps a failed job's exception only in the launching process.
- :class:`CheckLauncher` refuses, before a sweep starts, a launcher whose Hydra plugin is not
  installed, naming the package to install (``pip install hydra-ray-launcher``).
- :class:`SweepProgress` logs a sweep's overall progress: "job 17 of 135 started" and
  "job 17 of 135 finished (ok); 20 of 135 done", from whichever process runs the job.
"""

from __future__ import annotations

import importlib
import logging
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from experiments.io import ERROR_FILE, write_error

log = logging.getLogger(__name__)

__all__ = ["ERROR_FILE", "CheckLauncher", "RecordFailure", "SweepProgress", "check_launcher"]


class RecordFailure(Callback):
    """On a failed job, write its exception to ``<run dir>/error.txt`` and log it."""

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if job_return.status != JobStatus.FAILED:
            return
        exc = job_return._return_value  # reading .return_value would re-raise it
        if not isinstance(exc, BaseException):
            return
        write_error(Path(config.hydra.runtime.output_dir), exc)
        log.error("run failed: %s: %s", type(exc).__name__, exc)


# Launcher plugin modules and the package that installs each.
PLUGIN_PACKAGES = {
    "hydra_plugins.hydra_ray_launcher": "hydra-ray-launcher",
    "hydra_plugins.hydra_submitit_launcher": "hydra-submitit-launcher",
    "hydra_plugins.hydra_joblib_launcher": "hydra-joblib-launcher",
    "hydra_plugins.hydra_rq_launcher": "hydra-rq-launcher",
}


class LauncherMissing(ImportError):
    """The chosen Hydra launcher's plugin is not installed."""


def check_launcher(target: str, choice: str | None = None) -> None:
    """Imports a launcher class path; a :class:`LauncherMissing` naming the package when its
    plugin is not installed."""
    module, _, name = str(target).rpartition(".")
    try:
        found = getattr(importlib.import_module(module), name, None)
    except ImportError:
        found = None
    if found is not None:
        return
    package = next((pkg for prefix, pkg in PLUGIN_PACKAGES.items() if module.startswith(prefix)),
                   None)
    what = f"hydra/launcher={choice}" if choice else f"launcher {target}"
    hint = f"pip install {package}" if package else f"install the plugin that provides {target}"
    raise LauncherMissing(f"{what} needs its Hydra plugin, which is not installed: {hint}")


class CheckLauncher(Callback):
    """Before a sweep, refuse a launcher whose plugin is missing (with the install command).

    Hydra turns an exception of a callback into a warning and goes on to fail on the launcher
    with "Unknown plugin class"; so this one ends the sweep itself (``SystemExit`` with the
    message, exit status 1) before any job starts.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        target = OmegaConf.select(config, "hydra.launcher._target_")
        if not target:
            return
        choice = OmegaConf.select(config, "hydra.runtime.choices", default={}) or {}
        try:
            check_launcher(str(target), choice.get("hydra/launcher"))
        except LauncherMissing as exc:
            log.error("%s", exc)
            raise SystemExit(f"error: {exc}") from exc


def sweep_size(config: DictConfig) -> int | None:
    """Jobs of a multirun: the product of the swept values, as Hydra's basic sweeper forms it
    (``hydra.sweeper.params``, then the command line's overrides, the latter winning); None
    when it cannot be told (another sweeper, or a sweep type it does not list)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    sweeper = str(OmegaConf.select(config, "hydra.sweeper._target_", default="") or "")
    if not sweeper.endswith("BasicSweeper"):
        return None
    params = OmegaConf.select(config, "hydra.sweeper.params", default=None) or {}
    overrides = [f"{k}={v}" for k, v in params.items()]
    overrides += list(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
        batches = BasicSweeper.split_arguments(parsed, None)
    except Exception:  # a glob() or range sweep this parser cannot expand alone
        return None
    return sum(len(b) for b in batches)


class SweepProgress(Callback):
    """Logs "job N of M" as each job of a sweep starts and ends, and how many are done.

    The sweep's size is written to ``<sweep dir>/.progress/total`` when the sweep starts; each
    finished job leaves a marker there, so jobs in worker processes (joblib, Slurm) count
    together.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        folder = _progress_dir(config)
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.glob("job-*"):
            old.unlink()
        total = sweep_size(config)
        (folder / "total").write_text(f"{total if total is not None else '?'}\n")
        log.info("sweep of %s jobs into %s", total if total is not None else "?",
                 config.hydra.sweep.dir)

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        if not _is_multirun(config):
            return
        num, total = _job(config)
        overrides = " ".join(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
        log.info("job %d of %s started: %s", num + 1, total, overrides)

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if not _is_multirun(config):
            return
        num, total = _job(config)
        status = "ok" if job_return.status == JobStatus.COMPLETED else "failed"
        folder = _progress_dir(config)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"job-{num}").write_text(status + "\n")
        done = len(list(folder.glob("job-*")))
        log.info("job %d of %s finished (%s); %d of %s done", num + 1, total, status, done, total)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        folder = _progress_dir(config)
        states = [p.read_text().strip() for p in folder.glob("job-*")]
        log.info("sweep done: %d jobs, %d ok, %d failed (%s)", len(states),
                 states.count("ok"), states.count("failed"), config.hydra.sweep.dir)


def _is_multirun(config: DictConfig) -> bool:
    return OmegaConf.select(config, "hydra.mode", default=None) == RunMode.MULTIRUN


def _progress_dir(config: DictConfig) -> Path:
    return Path(str(config.hydra.sweep.dir)) / ".progress"


def _job(config: DictConfig) -> tuple[int, str]:
    num = int(OmegaConf.select(config, "hydra.job.num", default=0) or 0)
    try:
        total = (_progress_dir(config) / "total").read_text().strip()
    except OSError:
        total = "?"
    return num, total
