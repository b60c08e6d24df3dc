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

PLOTS = {
    "success_rate": (("eval/success_rate",), "evaluation success rate"),
    "episode_length": (("charts/episode_length", "eval/episode_length",
                        "charts/episodes_per_epoch"), "episode length (steps)"),
    "losses": (("losses/actor", "losses/critic"), "loss"),
}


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
    """Writes the PNGs of :data:`PLOTS` whose tags are present; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (tags, ylabel) in PLOTS.items():
        present = [t for t in tags if t in scalars]
        if not present:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5))
        twin = None
        for tag in present:
            steps, values = scalars[tag]
            # Episodes per epoch live on another scale: a second axis.
            target = ax
            if tag == "charts/episodes_per_epoch":
                twin = twin or ax.twinx()
                target = twin
                target.set_ylabel("episodes per epoch")
            target.plot(steps, values, marker="o", ms=3, lw=1.2, label=tag,
                        color=f"C{tags.index(tag)}")
        ax.set_xlabel("training steps (agent actions)")
        ax.set_ylabel(ylabel)
        if name == "success_rate":
            ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        handles = ax.get_legend_handles_labels()
        if twin is not None:
            extra = twin.get_legend_handles_labels()
            handles = (handles[0] + extra[0], handles[1] + extra[1])
            ax.set_zorder(twin.get_zorder() + 1)  # the legend above the second axis' lines
            ax.patch.set_visible(False)
        ax.legend(*handles, fontsize=7, loc="best", framealpha=0.9)
        ax.set_title(f"{title} {name.replace('_', ' ')}".strip(), fontsize=9)
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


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
