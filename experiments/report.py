"""Gather the runs of a sweep into a table, a markdown report and plots.

``python -m experiments.report <multirun_dir> [<dir> ...] [--out DIR]`` finds every run under
the given folders (a folder with ``.hydra/overrides.yaml`` or a ``metrics.json`` of
``experiments.run``) and writes into ``--out`` (default: the first folder):

- ``results.csv``: one row per run, failed runs included (``status`` and ``error``);
- ``episodes.csv``: one row per episode of the runs that finished;
- ``results.md``: planners x controllers with success rate, median time to goal, wall hits,
  replans, arrival speed, graph nodes, build time and path ratio, each as mean +- standard
  deviation over seeds; success per layout; the failed runs with their errors;
- ``bars.png``, ``trajectories.png``, ``success_vs_size.png``.

A run without ``metrics.json`` is failed; the tables, their definitions (path ratio, plan
ratio) and the plots are those of :mod:`experiments.results`, the library behind this command.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

import pandas as pd

from experiments.results import (
    EPISODE_COLUMNS,
    INCOMPLETE,
    NO_PLANNER,
    RUN_COLUMNS,
    TABLE,
    NoRuns,
    collect,
    find_runs,
    group_keys,
    plot_bars,
    plot_success_vs_size,
    plot_trajectory_grid,
    read_run,
    success_by_layout,
    summary_table,
    to_markdown,
    write_report,
)

# The library of this command is experiments.results; its names are re-exported here for code
# that imported them from this entry point.
__all__ = ["EPISODE_COLUMNS", "INCOMPLETE", "NO_PLANNER", "RUN_COLUMNS", "TABLE", "NoRuns",
           "collect", "find_runs", "group_keys", "main", "plot_bars", "plot_success_vs_size",
           "plot_trajectory_grid", "read_run", "success_by_layout", "summary_table",
           "to_markdown", "write_report"]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.report", description=__doc__
                                     .split("\n")[0])
    parser.add_argument("dirs", nargs="+", help="multirun (or run) folders to gather")
    parser.add_argument("--out", default=None, help="output folder (default: the first dir)")
    parser.add_argument("--dpi", type=int, default=100, help="resolution of the plots")
    parser.add_argument("--grid-where", nargs="*", default=[], metavar="COLUMN=VALUE",
                        help="only these runs in trajectories.png, e.g. planner=convex")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    bad = [w for w in args.grid_where if "=" not in w]
    if bad:
        parser.error(f"--grid-where takes COLUMN=VALUE, got {bad}")
    where = dict(w.split("=", 1) for w in args.grid_where)
    try:
        paths = write_report(args.dirs, args.out, args.dpi, where)
    except (NoRuns, ValueError) as exc:
        parser.error(str(exc))
    runs = pd.read_csv(paths["results.csv"])
    failed = runs[runs["status"] == "failed"]
    skipped = runs[runs["status"] == "incomplete"]
    print(f"{len(runs)} runs, {len(failed)} failed, {len(skipped)} incomplete (skipped)")
    for r in failed.itertuples():
        print(f"  failed: {r.run}: {r.error}")
    for r in skipped.itertuples():
        print(f"  incomplete: {r.run}: {r.error}")
    for name, p in paths.items():
        print(f"{name:20s} {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
