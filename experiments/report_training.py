"""Training curves: ``python -m experiments.report_training <run_dir> [--out DIR]``.

Reads the TensorBoard events of a training run (``experiments.train``; events anywhere under
``run_dir``) and writes PNG plots against training steps (agent actions), as in the reference's
figures 4.12 to 4.14:

- ``success_rate.png``: ``eval/success_rate`` per epoch;
- ``episode_length.png``: ``charts/episode_length`` (training) and ``eval/episode_length``, and
  ``charts/episodes_per_epoch``;
- ``losses.png``: ``losses/actor`` and ``losses/critic``.

Also prints the success curve as a table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from maze.charts import TRAINING_PLOTS, training_curves

PLOTS = TRAINING_PLOTS


class NoEvents(FileNotFoundError):
    """A directory without TensorBoard event files."""


def read_scalars(run_dir: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """All scalars of the event files under ``run_dir``: ``tag -> (steps (N,), values (N,))``.

    Files are read in name order (a resumed run appends a second file); a step logged twice keeps
    its last value.

    Raises:
        NoEvents: no ``events.out.tfevents.*`` file under ``run_dir``.
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_dir = Path(run_dir)
    files = sorted(run_dir.rglob("events.out.tfevents.*"))
    if not files:
        raise NoEvents(f"{run_dir}: no TensorBoard event files (events.out.tfevents.*) in it; "
                       f"give the directory of a `python -m experiments.train` run")
    merged: dict[str, dict[int, float]] = {}
    for path in files:
        acc = EventAccumulator(str(path), size_guidance={"scalars": 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            series = merged.setdefault(tag, {})
            for event in acc.Scalars(tag):
                series[int(event.step)] = float(event.value)
    return {tag: (np.array(sorted(s)), np.array([s[k] for k in sorted(s)]))
            for tag, s in merged.items()}


def plot(scalars: dict[str, tuple[np.ndarray, np.ndarray]], out_dir: str | Path,
         title: str = "") -> list[Path]:
    """Writes the PNGs of :data:`PLOTS` whose tags are present; returns their paths
    (:func:`maze.charts.training_curves`)."""
    import matplotlib

    matplotlib.use("Agg")
    return training_curves(scalars, out_dir, title=title)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.report_training",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", help="a training run directory (outputs/train/<task>/<time>)")
    parser.add_argument("--out", default=None, help="where the PNGs go (default: run_dir)")
    args = parser.parse_args(argv)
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
