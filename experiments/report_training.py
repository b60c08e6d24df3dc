"""Training curves: ``python -m experiments.report_training <run_dir> [--out DIR]``.

Reads the TensorBoard events of a training run (``experiments.train``; events anywhere under
``run_dir``) and writes PNG plots against training steps (agent actions), as in the reference's
figures 4.12 to 4.14:

- ``success_rate.png``: ``eval/success_rate`` per epoch;
- ``episode_length.png``: ``charts/episode_length`` (training) and ``eval/episode_length``, and
  ``charts/episodes_per_epoch``;
- ``losses.png``: ``losses/actor`` and ``losses/critic``.

Also prints the success curve as a table.

``python -m experiments.report_training --ablations <sweep_dir> [--readme README.md]`` reads the
``result.json`` of every run of an ablation sweep (``python -m experiments.train -m
+sweep=ablations``) and prints a markdown table of the last evaluation's success per setting
(HER strategy, action repeat, chained hops: mean +- sd over seeds, and each seed's); with
``--readme`` it replaces the table between the ``<!-- ablations:start -->`` and
``<!-- ablations:end -->`` markers of that file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from experiments.charts import TRAINING_PLOTS
from experiments.tensorboard import NoEvents, plot, read_scalars

PLOTS = TRAINING_PLOTS
# Reading the events and drawing the curves is library code (experiments.tensorboard),
# re-exported here for code that imported it from this entry point.
__all__ = ["END", "PLOTS", "START", "NoEvents", "ablation_rows", "ablation_table", "main", "plot",
           "read_scalars", "replace_between_markers"]


START, END = "<!-- ablations:start -->", "<!-- ablations:end -->"


def ablation_rows(sweep_dir: str | Path) -> list[dict]:
    """One row per setting of an ablation sweep: ``strategy``, ``repeat``, ``hops``, the last
    evaluation's success of each seed (``seeds``: ``{seed: success}``), ``episodes`` and
    ``agent_steps`` (of the first seed), ``wall_s`` (mean).

    Raises:
        FileNotFoundError: no ``result.json`` under ``sweep_dir``.
    """
    from experiments.results import training_results

    rows: dict[tuple, dict] = {}
    for r in training_results(sweep_dir):
        cfg = r["config"]
        key = (cfg["rl"]["replay"]["strategy"], int(cfg["task"].get("action_repeat") or 1),
               int(cfg["task"].get("chain_hops") or 1))
        row = rows.setdefault(key, {"strategy": key[0], "repeat": key[1], "hops": key[2],
                                    "seeds": {}, "episodes": r["total_episodes"],
                                    "agent_steps": r["total_agent_steps"], "wall": []})
        row["seeds"][int(cfg["seed"])] = float(r["success_per_epoch"][-1]["success_rate"])
        row["wall"].append(float(r["wall_time_s"]))
    order = {"next": 0, "future": 1, "final": 2, "none": 3}
    out = sorted(rows.values(), key=lambda x: (order.get(x["strategy"], 9), -x["repeat"],
                                               -x["hops"]))
    for row in out:
        row["wall_s"] = float(np.mean(row.pop("wall")))
    return out


def ablation_table(rows: list[dict]) -> str:
    """The markdown table of :func:`ablation_rows`."""
    lines = ["| HER | action repeat | chained hops | success (mean ± sd) | per seed | "
             "episodes | wall s / run |", "|---|---|---|---|---|---|---|"]
    from experiments.results import seed_cells

    for r in rows:
        mean, seeds = seed_cells(r["seeds"])
        lines.append(f"| {r['strategy']} | {r['repeat']} | {'on' if r['hops'] > 1 else 'off'} "
                     f"| {mean} | {seeds} | {r['episodes']} | "
                     f"{r['wall_s']:.0f} |")
    return "\n".join(lines)


def replace_between_markers(text: str, table: str) -> str:
    """``text`` with the part between :data:`START` and :data:`END` replaced by ``table``.

    Raises:
        ValueError: the markers are missing or out of order.
    """
    from experiments.results import replace_between

    return replace_between(text, table, START, END)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.report_training",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", nargs="?", help="a training run directory "
                        "(outputs/train/<task>-<rl>-s<seed>/<time>-<pid>)")
    parser.add_argument("--out", default=None, help="where the PNGs go (default: run_dir)")
    parser.add_argument("--ablations", default=None, help="an ablation sweep directory")
    parser.add_argument("--readme", default=None, help="with --ablations: the file whose "
                        "marked table is replaced")
    args = parser.parse_args(argv)
    if args.ablations:
        try:
            table = ablation_table(ablation_rows(args.ablations))
        except FileNotFoundError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(table)
        if args.readme:
            path = Path(args.readme)
            try:
                path.write_text(replace_between_markers(path.read_text(), table))
            except ValueError as exc:
                print(f"error: {path}: {exc}", file=sys.stderr)
                return 2
            print(f"wrote the table into {path}")
        return 0
    if args.run_dir is None:
        parser.error("give a run directory, or --ablations <sweep_dir>")
    try:
        scalars = read_scalars(args.run_dir)
    except NoEvents as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    written = plot(scalars, args.out or args.run_dir, title=Path(args.run_dir).name)
    if "eval/success_rate" in scalars:
        steps, values = scalars["eval/success_rate"]
        print(f"{'epoch':>5} {'steps':>10} {'success':>8}")
        for i, (s, v) in enumerate(zip(steps, values, strict=True)):
            print(f"{i + 1:5d} {s:10d} {v:8.2f}")
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
