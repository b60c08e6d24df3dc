"""Entry points (run, train, plan, report, figures, bench) over one evaluation library.

Each command is a thin command line over a library module of its own (``runner`` behind
``run``, ``training`` behind ``train``, ``results`` behind ``report``, ``tensorboard`` behind
``report_training``); the commands import libraries only, never one another.

The evaluation API is importable from the package itself (loaded on first use, so that
``import experiments`` stays light)::

    import experiments
    result = experiments.evaluate(policy, family="boards", episodes=1, seeds=range(5))
    result.records, result.summary, result.interval("success")

Importing the package registers the resolvers that name run folders (:mod:`experiments.io`).
"""

from __future__ import annotations

from experiments import io as _io  # noqa: F401

# (not ``report``: that name is the module experiments.report; the evaluation library's
# printer stays experiments.evaluation.report)
_EVALUATION = ("Evaluation", "Setup", "Target", "compare", "evaluate", "run_episode", "summarize",
               "table")
_STATS = ("iqm", "probability_of_improvement")

__all__ = [*_EVALUATION, *_STATS]


def __getattr__(name: str):
    if name in _EVALUATION:
        from experiments import evaluation

        return getattr(evaluation, name)
    if name in _STATS:
        from experiments import stats

        return getattr(stats, name)
    raise AttributeError(f"module 'experiments' has no attribute {name!r}")
