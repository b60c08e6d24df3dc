"""Every picture of the handbook, made anew from the current code: ``make figures``, or
``python -m experiments.docs_figures --out docs [--only gif,planners,...] [--list]``.

Each picture has one producer here (a function ``out_dir -> written files``), so a picture in
``docs/`` is never a leftover of older code: the README's animation of the ball on the wooden
board, every planner on the classic layout, the speed profile along the wooden course, a course
run coloured by speed, the built-in boards, the vision pictures, the training curves of the
shipped policies and the sweep report. Nothing is written into ``docs/`` unless ``--out`` says
so (the default is ``outputs/figures``).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[1]
GIF_EVERY = 10  # env steps per animation frame (10 frames per simulated second)
GIF_WIDTH = 300  # pixels


def _agg():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _course_run(board: str = "wooden", controller: str = "cmpc", seed: int = 0):
    """One course run (``+planner=course``) through the evaluation library, with its track."""
    from experiments.evaluation import Setup, compare

    setup = Setup(controller=controller, planner="course")
    res = compare([setup], layouts=[board], seeds=[seed], course=True, keep_episodes=True)
    return res[setup.name]


def wooden_gif(out: Path) -> list[Path]:
    """``wooden.gif``: the ball on the wooden board along its course (cmpc), drawn from the
    board's geometry every 0.1 s of simulated time, the path behind it coloured by speed."""
    import imageio.v2 as imageio

    from maze import Maze, render
    from maze.constants import STEEL_BALL_RADIUS

    plt = _agg()
    res = _course_run()
    epi, rec = res.episodes[0], res.records[0]
    m = Maze.named("wooden")
    ex, speeds = epi.executed, epi.speeds
    w, h = m.size_m
    fig, (ax,) = render.new_figure(1, size=4.0)
    fig.set_size_inches(4.0, 4.0 * h / w + 0.45)
    frames = []
    vmax = max(float(np.percentile(speeds, 99)), 0.05) if len(speeds) else 0.3
    render.draw_layout(ax, m, title=None)
    ball = plt.Circle(tuple(ex[0]), STEEL_BALL_RADIUS, color="#c0c0c0", ec="k", lw=0.8,
                      zorder=8)
    ax.add_patch(ball)
    text = ax.text(0.01, 1.01, "", transform=ax.transAxes, fontsize=8, va="bottom")
    fig.tight_layout()
    trail = None
    steps = list(range(0, len(ex), GIF_EVERY)) + [len(ex) - 1]
    for k in steps:
        if trail is not None:
            trail.remove()
        if k > 1:
            from experiments.charts import _speed_line

            trail = _speed_line(ex[:k + 1], speeds[:k], vmax)
            ax.add_collection(trail)
        else:
            trail = None
        ball.center = tuple(ex[k])
        text.set_text(f"cmpc on the wooden course  t = {k * 0.01:5.1f} s")
        frames.append(render.figure_to_rgb(fig))
    plt.close(fig)
    path = out / "wooden.gif"
    path.parent.mkdir(parents=True, exist_ok=True)
    scale = GIF_WIDTH / frames[0].shape[1]
    if scale < 1:
        import cv2

        frames = [cv2.resize(f, (GIF_WIDTH, round(f.shape[0] * scale)),
                             interpolation=cv2.INTER_AREA) for f in frames]
    durations = [0.1] * (len(frames) - 1) + [2.0]  # hold the finish
    imageio.mimsave(path, frames, duration=durations, loop=0)
    log.info("wrote %s (%s, %.2f s)", path, "finished" if rec["success"] else rec["reason"],
             rec["time_s"])
    return [path]


def planners_png(out: Path) -> list[Path]:
    """``planners.png``: every registered planner's graph on ``classic`` at the run's clearance,
    with the plan from start to goal, each panel titled with its node count."""
    import planners
    from maze import Maze, render
    from maze.geometry import STEEL_BALL_RADIUS

    plt = _agg()
    m = Maze.named("classic")
    names = [n for n in planners.available() if n != "course"]
    fig, axes = render.new_figure(len(names), size=3.2, ncols=5)
    wall, hole = m.clearances(STEEL_BALL_RADIUS)
    for ax, name in zip(axes, names, strict=False):
        g = planners.build(name, m, clearance=wall, hole_clearance=hole, seed=0)
        try:
            path, note = g.plan(m.start_xy, m.goal_xy), ""
        except planners.NoPath:  # a sampling planner at its default budget may not join them
            path, note = None, ", no path"
        render.draw_graph(ax, g, m, path=path, title=f"{name}: {len(g.nodes)} nodes{note}")
    handles: dict = {}
    for ax in axes:
        for hd, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label.split(" (")[0], hd)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=len(handles),
               fontsize=8, frameon=False)
    path = render.save_figure(fig, out / "planners.png", dpi=90)
    plt.close(fig)
    return [path]


def _command(*args: str) -> None:
    """Another entry point, run as its own process (entry points never import each other)."""
    import subprocess

    subprocess.run([sys.executable, "-m", *args], cwd=ROOT, check=True)


def speed_profile_png(out: Path) -> list[Path]:
    """``speed_profile.png``: the profile along the wooden course at the env's 5-degree tilt."""
    path = out / "speed_profile.png"
    _command("experiments.profile_figure", "--out", str(path.resolve()))
    return [path]


def wooden_course_png(out: Path) -> list[Path]:
    """``wooden_course.png``: a cmpc course run on the wooden board coloured by speed, wall
    hits and the fall (if any) marked."""
    from experiments.charts import run_trajectories
    from maze import Maze

    res = _course_run()
    epi = res.episodes[0]
    rec = dict(res.records[0], episode=0)
    track = {"paths": epi.paths, "executed": epi.executed, "speeds": epi.speeds,
             "events": epi.events}
    return [run_trajectories(out / "wooden_course.png", Maze.named("wooden"), None, [rec],
                             [track])]


def boards_png(out: Path) -> list[Path]:
    """``boards/<name>.png``: the built-in boards with their course and narrow passages;
    ``boards/hard.png``: the suite's hard family in one picture."""
    from maze import suite

    return [*suite.write_pictures(out / "boards"), suite.write_family_picture(out / "boards")]


def vision_png(out: Path) -> list[Path]:
    """``vision/*.png``: a camera frame, the map read off it, an episode from pixels."""
    _command("experiments.bench", "vision", "--figures", str((out / "vision").resolve()))
    return sorted((out / "vision").glob("*.png"))


def learning_png(out: Path) -> list[Path]:
    """``learning/<policy>_success.png``: the shipped policies' success during training, from
    the curves their export recorded (``checkpoints/<policy>.json``)."""
    plt = _agg()
    written = []
    for name in ("ddpg_local", "ddpg_local_vel", "ddpg_track"):
        info = json.loads((ROOT / "checkpoints" / f"{name}.json").read_text())
        curve = info.get("success_per_epoch") or []
        if not curve:
            log.warning("%s.json has no success curve; skipped", name)
            continue
        x = [c["episodes"] for c in curve]
        y = [c["success_rate"] for c in curve]
        fig, ax = plt.subplots(figsize=(5.0, 3.0))
        ax.plot(x, y, marker="o", ms=3)
        ax.set_xlabel("training episodes")
        ax.set_ylabel("success rate (evaluation)")
        ax.set_ylim(min(0.0, min(y)) - 0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.set_title(f"{name}: success during training", fontsize=9)
        fig.tight_layout()
        path = out / "learning" / f"{name}_success.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def worst_turn(m, reached=None, near: float = 0.02) -> tuple[np.ndarray, float]:
    """The course's most dangerous turn: the interior waypoint whose turn (degrees) is sharp
    and whose nearest hole edge is closest beyond it, scored by ``turn / (1 mm + gap)``.

    Args:
        m: a maze with a course.
        reached: optional ``(T, 2)`` tracks; only waypoints every track came within ``near``
            metres of are candidates (all, when none is).
        near: m.

    Returns:
        ``((2,) the waypoint, m; its turn in degrees)``.
    """
    c = np.asarray(m.course, dtype=float)
    a, b = c[1:-1] - c[:-2], c[2:] - c[1:-1]
    cos = (a * b).sum(1) / np.maximum(np.hypot(*a.T) * np.hypot(*b.T), 1e-12)
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    gap = m.geometry.hole_distance(c[1:-1])
    gap = np.where(np.isfinite(gap), gap, 1.0)
    score = turn / (1e-3 + gap)
    if reached:
        ok = np.ones(len(score), dtype=bool)
        for track in reached:
            t = np.asarray(track, dtype=float).reshape(-1, 2)
            d = np.hypot(c[1:-1, None, 0] - t[None, :, 0], c[1:-1, None, 1] - t[None, :, 1])
            ok &= d.min(axis=1) <= near
        if ok.any():
            score = np.where(ok, score, -np.inf)
    k = int(np.argmax(score))
    return c[1 + k], float(turn[k])


def learned_turn_png(out: Path, board: str | None = None, half: float = 0.04) -> list[Path]:
    """``learning/worst_turn.png``: the learned low level (``ddpg``) and the MPC (``cmpc``) on a
    course run of a hard board, at its most dangerous turn (:func:`worst_turn`), side by side,
    each trajectory coloured by speed (one scale), wall hits and falls marked."""
    from experiments.charts import _speed_line
    from experiments.evaluation import Setup, compare
    from maze import Maze, render

    plt = _agg()
    if board is None:
        board = "wooden_hard" if "wooden_hard" in Maze.names() else "wooden"
    m = Maze.named(board)
    setups = [Setup(controller="ddpg", planner="course"), Setup(controller="cmpc",
                                                                planner="course")]
    res = compare(setups, layouts=[m], seeds=[0], course=True, keep_episodes=True)
    epis = {name: r.episodes[0] for name, r in res.items()}
    centre, turn = worst_turn(m, [e.executed for e in epis.values()])
    vmax = max(max((float(np.percentile(e.speeds, 99)) for e in epis.values()
                    if len(e.speeds)), default=0.3), 0.05)
    fig, axes = render.new_figure(2, size=4.0)
    line = None
    for ax, (name, epi) in zip(axes, epis.items(), strict=True):
        rec = res[name].records[0]
        render.draw_layout(ax, m, title=None)
        if epi.paths:
            ax.plot(*np.asarray(epi.paths[0]).T, color="0.6", lw=0.8, ls="--", zorder=2,
                    label="plan")
        if len(epi.executed) > 1:
            line = _speed_line(epi.executed, epi.speeds, vmax)
            ax.add_collection(line)
        hits = [xy for _, kind, xy in epi.events if kind == "hit"]
        if hits:
            ax.scatter(*np.asarray(hits).T, marker="x", color="tab:red", s=18, zorder=5,
                       label="wall hit")
        falls = [xy for _, kind, xy in epi.events if kind in ("hole", "fell")]
        if falls:
            ax.scatter(*np.asarray(falls).T, marker="o", facecolor="none", color="k", s=60,
                       zorder=6, label="fall")
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        done = "finished" if rec.get("success") else f"not finished ({rec.get('reason')})"
        ax.set_title(f"{name}: {done}, {rec.get('wall_hits', 0)} hits", fontsize=8)
    handles: dict = {}
    for ax in axes:
        for hd, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, hd)
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=4, fontsize=7,
               frameon=False, bbox_to_anchor=(0.45, -0.08))
    if line is not None:
        fig.colorbar(line, ax=axes, shrink=0.8, label="ball speed (m/s)")
    fig.suptitle(f"{board}: the turn of {turn:.0f} degrees at ({centre[0]:.3f}, "
                 f"{centre[1]:.3f}) m", fontsize=9)
    path = out / "learning" / "worst_turn.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return [path]


def course_hops_png(out: Path, seed: int = 2100, n: int = 60) -> list[Path]:
    """``learning/course_hops.png``: the hops of ``task.courses`` on a hard training board: its
    ``course`` plan and ``n`` hops drawn along it (start dot, arrow to the goal, coloured by the
    goal's speed), with the board's holes beyond the turns."""
    import gymnasium as gym
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    import maze as _maze  # noqa: F401  (registers the env ids)
    from experiments.training import course_hops, training_hard_board
    from maze import render

    plt = _agg()
    m = training_hard_board(seed, (0.276, 0.231))
    hops = course_hops(m)
    env = gym.make("LabyrinthLocal-v0", maze=m, goal_velocity=True, min_goal_dist=0.015,
                   max_goal_dist=0.1, **hops).unwrapped
    fig, (ax,) = render.new_figure(1, size=6.0)
    render.draw_layout(ax, m, title=None, course=False)
    ax.plot(*hops["hop_path"].T, color="0.45", lw=0.8, ls="--", zorder=3, label="course plan")
    norm = Normalize(0.0, 0.2)
    cmap = plt.get_cmap("viridis")
    for k in range(n):
        obs, _ = env.reset(seed=k)
        a, g = obs["achieved_goal"][:2], obs["desired_goal"]
        colour = cmap(norm(float(np.hypot(*g[2:]))))
        ax.annotate("", xy=g[:2], xytext=a, zorder=4,
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.0})
        ax.plot(*a, "o", ms=2.5, color=colour, zorder=4)
    ax.plot([], [], "o", ms=3, color=cmap(0.0), label="hop start (arrow: to its goal)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=7,
              frameon=False)
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.7,
                 label="goal speed (m/s; 0: at rest)")
    ax.set_title(f"{m.name}: {n} hops along the course plan ({len(m.geometry.holes)} holes)",
                 fontsize=9)
    path = out / "learning" / "course_hops.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return [path]


# What each producer writes, relative to the output folder (a test checks that every picture
# the handbook and the README show is one of these).
OUTPUTS: dict[str, tuple[str, ...]] = {
    "gif": ("wooden.gif",),
    "planners": ("planners.png",),
    "profile": ("speed_profile.png",),
    "course": ("wooden_course.png",),
    "boards": ("boards/*.png",),
    "learning": ("learning/*_success.png",),
    "turn": ("learning/worst_turn.png",),
    "hops": ("learning/course_hops.png",),
    "vision": ("vision/*.png",),
    "results": ("results/*.png",),
    "corridor": ("control/racing_line.png", "control/overshoot.png"),
    "sim2real": ("sim2real/success_vs_level.png",),
}


def results_png(out: Path) -> list[Path]:
    """``results/*.png``: the planner and controller sweeps on the built-in layouts and their
    report (about 15 min on 2 cores): bars, success against size, trajectory thumbnails."""
    for exp in ("planners", "controllers"):
        _command("experiments.run", "-m", f"experiment={exp}",
                 f"hydra.sweep.dir=multirun/{exp}/figures")
    _command("experiments.report", "multirun/planners/figures", "multirun/controllers/figures",
             "--out", str((out / "results").resolve()), "--dpi", "70", "--grid-where",
             "planner=convex")
    return sorted((out / "results").glob("*.png"))


def corridor_png(out: Path) -> list[Path]:
    """``control/racing_line.png`` and ``control/overshoot.png``: the corridor and the racing
    line against the taut plan on ``wooden_hard``, and cmpc before and after at its worst turn
    (two course runs, about a minute)."""
    target = out / "control"
    _command("experiments.corridor_figure", "--out", str(target.resolve()))
    return [target / "racing_line.png", target / "overshoot.png"]


def sim2real_png(out: Path) -> list[Path]:
    """``sim2real/success_vs_level.png``: cmpc's success against the level of every
    perturbation on ``wooden`` and ``wooden_easy`` behind ``convex``, with and without online
    adaptation (``bench sim2real``, three levels; about 12 minutes of CPU on 2 cores)."""
    target = out / "sim2real"
    _command("experiments.bench", "sim2real", "--layouts", "boards/wooden_easy,boards/wooden",
             "--levels", "low,middle,high", "--controllers", "cmpc-id+adapt,cmpc-id",
             "--no-course", "--no-recovery", "--no-model", "--jobs", "2",
             "--out", str(target.resolve()))
    for extra in ("results.json", "robustness.txt"):
        (target / extra).unlink(missing_ok=True)  # the run's tables stay in its log
    return [target / "success_vs_level.png"]


FIGURES: dict[str, Callable[[Path], list[Path]]] = {
    "gif": wooden_gif,
    "planners": planners_png,
    "profile": speed_profile_png,
    "course": wooden_course_png,
    "boards": boards_png,
    "learning": learning_png,
    "turn": learned_turn_png,
    "hops": course_hops_png,
    "vision": vision_png,
    "results": results_png,
    "corridor": corridor_png,
    "sim2real": sim2real_png,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.docs_figures")
    parser.add_argument("--out", default="outputs/figures",
                        help="folder to write into (`make figures`: docs)")
    parser.add_argument("--only", default=None,
                        help=f"comma-separated figures (default all: {', '.join(FIGURES)})")
    parser.add_argument("--list", action="store_true", help="list the figures and stop")
    args = parser.parse_args(argv)
    if args.list:
        for name, fn in FIGURES.items():
            print(f"{name:<10} {(fn.__doc__ or '').strip().splitlines()[0]}")
        return 0
    chosen = list(FIGURES) if args.only is None else [x.strip() for x in args.only.split(",")
                                                      if x.strip()]
    unknown = [c for c in chosen if c not in FIGURES]
    if unknown:
        parser.error(f"unknown figure(s) {unknown}; known: {', '.join(FIGURES)}")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = Path(args.out)
    for name in chosen:
        for path in FIGURES[name](out):
            print(f"{name}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
