"""Statistics of results across seeds: interquartile mean, stratified bootstrap intervals,
probability of improvement.

A benchmark that reports one number per setup hides how much it moves from seed to seed. The
habit of Agarwal et al. (2021, "Deep Reinforcement Learning at the Edge of the Statistical
Precipice", the ``rliable`` library) is followed here: scores form a matrix ``(runs, tasks)`` --
for us a run is a seed and a task a layout family (or a layout) --, the aggregate is the
interquartile mean (IQM: the mean of the middle 50 % of all scores, robust to a few outlying runs
and less noisy than the median), and its 95 % confidence interval comes from a *stratified*
bootstrap: runs are resampled with replacement independently within each task, so every task
keeps its weight. The probability of improvement ``P(X > Y)`` of setup X over Y is the
Mann-Whitney statistic per task (ties count a half), averaged over tasks, with the same
bootstrap for its interval.

All functions take plain arrays and an injected ``np.random.Generator`` (or a seed); nothing here
knows about episodes (:mod:`experiments.evaluation` builds the matrices).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats as _stats

DEFAULT_REPS = 2000  # bootstrap resamples
DEFAULT_CONFIDENCE = 0.95


def iqm(scores) -> float:
    """Interquartile mean of all entries of ``scores`` (any shape): the mean of the middle 50 %
    (scipy's 25 % trimmed mean, as rliable computes it). NaN entries are left out; all-NaN: NaN.
    """
    x = np.asarray(scores, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    if not len(x):
        return float("nan")
    return float(_stats.trim_mean(x, proportiontocut=0.25))


def mean(scores) -> float:
    """Mean of the finite entries of ``scores`` (NaN when there are none)."""
    x = np.asarray(scores, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else float("nan")


def _matrix(scores) -> np.ndarray:
    m = np.asarray(scores, dtype=np.float64)
    if m.ndim == 1:
        m = m[:, None]
    if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
        raise ValueError(f"scores must be a (runs, tasks) matrix, got shape {np.shape(scores)}")
    return m


def _rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else int(rng))


def stratified_bootstrap(scores, statistic: Callable[[np.ndarray], float],
                         reps: int = DEFAULT_REPS, rng: np.random.Generator | int | None = None
                         ) -> np.ndarray:
    """``reps`` values of ``statistic`` on resampled ``(runs, tasks)`` matrices: for each task
    its runs are drawn with replacement independently of the other tasks.

    Returns:
        ``(reps,)`` float array.
    """
    m = _matrix(scores)
    gen = _rng(rng)
    n_runs, n_tasks = m.shape
    cols = np.arange(n_tasks)[None, :]
    out = np.empty(int(reps))
    for i in range(int(reps)):
        idx = gen.integers(0, n_runs, size=(n_runs, n_tasks))
        out[i] = statistic(m[idx, cols])
    return out


@dataclass(frozen=True)
class Interval:
    """A point estimate with its confidence interval.

    Attributes:
        value: the statistic on the observed scores (e.g. the IQM).
        low: lower end of the interval.
        high: upper end of the interval.
        runs: runs (seeds) behind it.
        tasks: tasks (families or layouts) behind it.
        confidence: the interval's level (0.95).
    """

    value: float
    low: float
    high: float
    runs: int
    tasks: int
    confidence: float = DEFAULT_CONFIDENCE

    def format(self, spec: str = ".2f", percent: bool = False) -> str:
        """``"0.93 [0.90, 0.96]"`` (or ``"93 % [90, 96]"`` with ``percent``)."""
        if not math.isfinite(self.value):
            return "-"
        if percent:
            return (f"{self.value * 100:.0f} % [{self.low * 100:.0f}, {self.high * 100:.0f}]")
        return f"{self.value:{spec}} [{self.low:{spec}}, {self.high:{spec}}]"

    def as_dict(self) -> dict:
        return {"value": self.value, "low": self.low, "high": self.high, "runs": self.runs,
                "tasks": self.tasks, "confidence": self.confidence}


def interval(scores, statistic: Callable[[np.ndarray], float] = iqm,
             reps: int = DEFAULT_REPS, confidence: float = DEFAULT_CONFIDENCE,
             rng: np.random.Generator | int | None = None) -> Interval:
    """``statistic`` of a ``(runs, tasks)`` score matrix with a percentile stratified-bootstrap
    interval (NaN scores -- e.g. a time of an episode that did not finish -- are left out by the
    default statistics). With a single run the interval is the point itself."""
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    m = _matrix(scores)
    value = float(statistic(m))
    if m.shape[0] < 2 or not math.isfinite(value):
        return Interval(value, value, value, m.shape[0], m.shape[1], confidence)
    boot = stratified_bootstrap(m, statistic, reps, rng)
    boot = boot[np.isfinite(boot)]
    if not len(boot):
        return Interval(value, value, value, m.shape[0], m.shape[1], confidence)
    tail = (1.0 - confidence) / 2.0 * 100.0
    lo, hi = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(value, float(lo), float(hi), m.shape[0], m.shape[1], confidence)


def _improvement(x: np.ndarray, y: np.ndarray) -> float:
    """Mean over tasks of P(X > Y) + P(X = Y) / 2 (Mann-Whitney, per task)."""
    per_task = []
    for t in range(x.shape[1]):
        a, b = x[:, t], y[:, t]
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        if not len(a) or not len(b):
            continue
        gt = (a[:, None] > b[None, :]).mean()
        eq = (a[:, None] == b[None, :]).mean()
        per_task.append(gt + 0.5 * eq)
    return float(np.mean(per_task)) if per_task else float("nan")


def probability_of_improvement(x, y, reps: int = DEFAULT_REPS,
                               confidence: float = DEFAULT_CONFIDENCE,
                               rng: np.random.Generator | int | None = None) -> Interval:
    """P(X > Y): how likely a run of setup X scores higher than a run of Y on a random task.

    Args:
        x: ``(runs_x, tasks)`` scores of X (higher is better).
        y: ``(runs_y, tasks)`` scores of Y on the same tasks (same column order).

    Returns:
        The probability with a stratified-bootstrap interval (both setups' runs resampled).
    """
    a, b = _matrix(x), _matrix(y)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same tasks: {a.shape[1]} vs {b.shape[1]} "
                         f"columns")
    value = _improvement(a, b)
    if min(a.shape[0], b.shape[0]) < 2:
        return Interval(value, value, value, min(a.shape[0], b.shape[0]), a.shape[1],
                        confidence)
    gen = _rng(rng)
    cols = np.arange(a.shape[1])[None, :]
    boot = np.empty(int(reps))
    for i in range(int(reps)):
        ia = gen.integers(0, a.shape[0], size=a.shape)
        ib = gen.integers(0, b.shape[0], size=b.shape)
        boot[i] = _improvement(a[ia, cols], b[ib, cols])
    tail = (1.0 - confidence) / 2.0 * 100.0
    lo, hi = np.nanpercentile(boot, [tail, 100.0 - tail])
    return Interval(value, float(lo), float(hi), min(a.shape[0], b.shape[0]), a.shape[1],
                    confidence)
