"""Pictures of the safe corridor and the racing line:
``python -m experiments.corridor_figure --out DIR [--board hard/wooden_hard] [--skip-runs]``.

Writes into ``DIR``:

- ``racing_line.png``: a hard board's course plan (``+planner=course``), its corridor (the
  convex free regions, outlined), and two panels: the taut plan at its speed profile (how the
  low level was led before) and the racing line at its speeds, both coloured by speed on one
  colour bar (m/s), axes in metres, each panel's time along the line in its title;
- ``overshoot.png`` (unless ``--skip-runs``): course runs of ``cmpc`` before (taut plan,
  nearest-obstacle rows) and after (racing line, corridor rows) on the same board and seed,
  zoomed on the turn where the first came closest to a hole (or fell into it), with that hole
  and its clearance drawn and both tracks coloured by speed.

Episodes run through the evaluation library; nothing is written outside ``DIR``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)


def _agg():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _line(ax, pts: np.ndarray, v: np.ndarray, norm, lw: float = 2.0):
    from matplotlib.collections import LineCollection

    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap="viridis", norm=norm, linewidths=lw, zorder=5)
    lc.set_array(0.5 * (v[:-1] + v[1:]))
    ax.add_collection(lc)
    return lc


def _corridor_patches(ax, cor, zorder: float = 2.0) -> None:
    from matplotlib.collections import PolyCollection

    polys = [r.vertices for r in cor.regions]
    ax.add_collection(PolyCollection(polys, facecolors=(0.2, 0.5, 0.9, 0.06),
                                     edgecolors=(0.2, 0.4, 0.8, 0.5), linewidths=0.4,
                                     zorder=zorder))


def _axes_in_metres(ax) -> None:
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.tick_params(labelsize=7)
    ax.locator_params(nbins=6)
    ax.set_xticks(ax.get_xticks())


def _plan(board: str):
    """The course plan of ``board``, its corridor, the taut speed profile and the racing line,
    at the settings a course run uses (cmpc's limits)."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    from controllers import PlanFollower, make_controller
    from experiments.evaluation import build_graph, resolve_layouts

    m = resolve_layouts(board)[0]
    env = gym.make("Labyrinth-v0", maze=m)
    low = make_controller("cmpc", env=env)
    graph = build_graph("course", m, env.unwrapped.board.ball.radius)
    follower = PlanFollower(maze=m, planner=graph, low=low, env=env)
    obs, _ = env.reset(seed=0, options={"start": m.course[0], "goal": m.course[-1]})
    follower.reset(obs)
    tracker = follower._tracker
    env.close()
    prof = tracker.profile
    return m, tracker.corridor, prof, tracker.trajectory


def racing_line_png(out: Path, board: str) -> Path:
    """``racing_line.png`` (module docstring)."""
    plt = _agg()
    from maze.render import draw_layout

    m, cor, prof, line = _plan(board)
    s, v = prof.sample(0.001)
    taut_pts = prof.point_at(s)
    vmax = max(float(v.max()), float(line.v.max()))
    norm = plt.Normalize(0.0, vmax)
    w, h = m.size_m
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 11.0 * h / (2 * w) + 1.2))
    for ax, pts, speed, title in (
            (axes[0], taut_pts, v, f"before: the taut plan at its speed profile, "
                                   f"{prof.duration():.1f} s"),
            (axes[1], line.points, line.v, f"after: the racing line, {line.duration:.1f} s "
                                           f"({line.length:.2f} m)")):
        draw_layout(ax, m, title=title, course=False, scale=False)
        _corridor_patches(ax, cor)
        lc = _line(ax, pts, speed, norm)
        ax.set_aspect("equal")
        ax.set_xticks(np.round(np.linspace(-w / 2, w / 2, 5), 3))
        ax.set_yticks(np.round(np.linspace(-h / 2, h / 2, 5), 3))
        _axes_in_metres(ax)
    cb = fig.colorbar(lc, ax=axes, fraction=0.025, pad=0.02)
    cb.set_label("speed (m/s)")
    fig.suptitle(f"{m.name}: its course, the corridor ({len(cor.regions)} convex free regions, "
                 f"outlined) and the line the ball is led along; same limits (per-axis "
                 f"acceleration {line.limits.accel:.2f} m/s^2)", fontsize=9)
    path = out / "racing_line.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def _runs(board: str, seed: int):
    from experiments.evaluation import Setup, compare

    before = Setup(controller="cmpc", planner="course", label="before",
                   follow={"use_corridor": False, "racing_line": False})
    after = Setup(controller="cmpc", planner="course", label="after")
    res = compare([before, after], layouts=[board], seeds=[seed], course=True,
                  keep_episodes=True)
    return res["before"].episodes[0], res["after"].episodes[0]


def overshoot_png(out: Path, board: str, seed: int = 0) -> Path:
    """``overshoot.png`` (module docstring)."""
    plt = _agg()
    from matplotlib.patches import Circle

    from experiments.evaluation import resolve_layouts
    from maze.render import draw_layout

    m = resolve_layouts(board)[0]
    holes = m.geometry.holes
    before, after = _runs(board, seed)
    ex = before.executed
    d = np.hypot(ex[:, None, 0] - holes[None, :, 0], ex[:, None, 1] - holes[None, :, 1]) \
        - holes[None, :, 2]
    k, j = np.unravel_index(int(np.argmin(d)), d.shape)
    centre = ex[k] if d[k, j] > 0 else holes[j, :2] + 0.7 * holes[j, 2] * (
        (ex[max(k - 3, 0)] - holes[j, :2]) / max(np.hypot(*(ex[max(k - 3, 0)] - holes[j, :2])),
                                                 1e-9))
    half = 0.018
    vmax = max(float(np.percentile(before.speeds, 99)), float(np.percentile(after.speeds, 99)),
               0.05)
    norm = plt.Normalize(0.0, vmax)
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 5.4))
    _, hole_margin = m.clearances(0.00635)
    for ax, epi, label in ((axes[0], before, "before"), (axes[1], after, "after")):
        draw_layout(ax, m, course=False, scale=False)
        ax.add_patch(Circle(tuple(holes[j, :2]), holes[j, 2] + hole_margin, fill=False,
                            ls="--", lw=1.0, ec="#b2182b", zorder=4,
                            label=f"hole + its {hole_margin * 1000:.1f} mm clearance"))
        lc = _line(ax, epi.executed, epi.speeds, norm, lw=2.2)
        for path in epi.paths[:1]:
            ax.plot(path[:, 0], path[:, 1], ":", color="#6a3d9a", lw=1.0, zorder=4,
                    label="plan (course)")
        ed = np.hypot(*(epi.executed - holes[j, :2]).T) - holes[j, 2]
        rec = epi.record
        what = "fell into the hole" if rec.get("holes") else \
            f"closest {ed.min() * 1000:.1f} mm from its edge"
        ax.set_title(f"{label}: {what}; episode "
                     f"{'finished' if rec.get('success') else rec.get('reason')}", fontsize=9)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_aspect("equal")
        ticks = np.round(np.linspace(-half, half, 5) + centre[:, None], 3)
        ax.set_xticks(ticks[0])
        ax.set_yticks(ticks[1])
        _axes_in_metres(ax)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=2)
    cb = fig.colorbar(lc, ax=axes, fraction=0.03, pad=0.02)
    cb.set_label("ball speed (m/s)")
    fig.suptitle(f"{m.name}, course run, seed {seed}: the turn where the ball came closest to a "
                 f"hole before (taut plan, nearest-obstacle rows) and the same turn after "
                 f"(racing line, corridor rows)", fontsize=9)
    path = out / "overshoot.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.corridor_figure")
    ap.add_argument("--out", default="outputs/figures", help="folder to write into")
    ap.add_argument("--board", default="hard/wooden_hard",
                    help="a board with a course (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-runs", action="store_true",
                    help="only the racing line (no episodes)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = [racing_line_png(out, args.board)]
    if not args.skip_runs:
        written.append(overshoot_png(out, args.board, args.seed))
    for p in written:
        print(f"picture: {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
