"""Hydra callbacks of the entry points.

:class:`RecordFailure` writes ``error.txt`` (exception and traceback) into the run directory of a
job that raised, so that ``python -m experiments.report`` can say why a sweep point has no
``metrics.json``. Hydra itself keeps a failed job's exception only in the launching process.
"""

from __future__ import annotations

import logging
import traceback
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)

ERROR_FILE = "error.txt"


class RecordFailure(Callback):
    """On a failed job, write its exception to ``<run dir>/error.txt`` and log it."""

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if job_return.status != JobStatus.FAILED:
            return
        exc = job_return._return_value  # reading .return_value would re-raise it
        if not isinstance(exc, BaseException):
            return
        out = Path(config.hydra.runtime.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        (out / ERROR_FILE).write_text(f"{type(exc).__name__}: {exc}\n\n{text}")
        log.error("run failed: %s: %s", type(exc).__name__, exc)
