"""The speed profile along a board's course: ``python -m experiments.profile_figure [--out F]``.

Draws the board with its course coloured by the fastest speed of the profile
(:func:`planners.speed_profile`, at the settings a run uses: the env's 5-degree tilt limit, the
plan follower's 0.5 m/s top speed and 60 % of the tilt's acceleration, stop at the goal) and the
speed against arc length beneath it. Uses the built-in ``wooden`` board when present, else the
practice board of the tests.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import planners
from maze import Maze
from maze.geometry import STEEL_BALL_RADIUS

PRACTICE = Path(__file__).resolve().parents[1] / "tests" / "planners" / "data" / "practice.yaml"


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from maze.render import draw_layout

    ap = argparse.ArgumentParser(prog="python -m experiments.profile_figure")
    ap.add_argument("--out", default="outputs/figures/speed_profile.png")
    ap.add_argument("--tilt-deg", type=float, default=5.0,
                    help="tilt limit, degrees (default: the env's, %(default)s)")
    ap.add_argument("--max-speed", type=float, default=0.5,
                    help="top speed, m/s (default: the plan follower's, %(default)s)")
    ap.add_argument("--share", type=float, default=0.6,
                    help="share of the tilt's acceleration the profile uses (default: the plan "
                         "follower's, %(default)s)")
    args = ap.parse_args(argv)
    m = Maze.named("wooden") if "wooden" in Maze.names() else Maze.from_file(PRACTICE)
    g = planners.build("course", m, *m.clearances(STEEL_BALL_RADIUS))
    path = g.plan(m.course[0], m.course[-1], shortcut=True)
    a = args.share * planners.max_accel_for_tilt(math.radians(args.tilt_deg))
    prof = planners.speed_profile(path, a, args.max_speed, cspace=g.cspace)
    s, v = prof.sample(0.001)
    xy = prof.point_at(s)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(6.4, 8.2), gridspec_kw={"height_ratios": [3, 1.3]})
    draw_layout(ax, m, title=f"{m.name}: course at the profile's speed "
                f"({args.tilt_deg:g} deg tilt limit, a = {a:.2f} m/s^2)")
    seg = np.stack([xy[:-1], xy[1:]], axis=1)
    lc = LineCollection(seg, cmap="viridis", linewidths=2.2, zorder=5)
    lc.set_array((v[:-1] + v[1:]) / 2)
    ax.add_collection(lc)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.tick_params(labelsize=7)
    cb = fig.colorbar(lc, ax=ax, fraction=0.04, pad=0.02)
    cb.set_label("speed (m/s)")
    bx.plot(s, v, color="#2a6f97", lw=1.2, label="fastest speed")
    bx.scatter(prof.s[1:-1], np.minimum(prof.limit[1:-1], args.max_speed), s=6, color="#d62728",
               zorder=3, label="corner limits")
    bx.set_xlabel("arc length s (m)")
    bx.set_ylabel("speed (m/s)")
    bx.set_xlim(0, prof.length)
    bx.set_ylim(0, args.max_speed * 1.08)
    bx.legend(fontsize=7, loc="lower center")
    bx.set_title(f"{prof.length:.2f} m in {prof.duration():.1f} s at the profile "
                 f"({prof.length / prof.duration():.2f} m/s mean)", fontsize=9)
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(f"picture: {out}; {prof.length:.3f} m, {prof.duration():.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
