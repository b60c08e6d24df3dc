"""Sim to real: ``python -m experiments.bench sim2real [--quick] [--out DIR] [...]``.

What each low level loses when the physics is not the one it was identified, tuned or trained on
(:mod:`maze.perturb`), and how fast the model-based one adapts:

1. **Robustness.** Each perturbation at three levels (:data:`LEVELS`, with units) for each
   controller behind ``convex`` (``cmpc`` with and without online adaptation, ``mpc``, ``ddpg``)
   on the suite families (their quick subsets) and the hard boards, and course runs on boards
   with a course (nominal and middle levels). Success, falls, pace and wall hits per metre, each
   relative to the same controller at the nominal physics in the same run (the same episodes: a
   perturbation is drawn from its own stream and leaves starts and goals alone). A table per
   family, and a picture: success against level, one panel per perturbation, a line per
   controller.
2. **Recovery.** A step change of one parameter 3 s into a run (a serpentine of lanes 3 cm wide
   and no holes, about 2.5 m along its course, so that the tracking error is the controller's
   alone): the time until cmpc's tracking error (RMS over the last 2 s) is back within 1.2 x that
   of the same run without the change, at the same time, and stays there for 3 s; with and
   without adaptation.
3. **Model.** The one-second open-loop prediction error of today's least-squares model and of the
   identified actuator + ball model (:mod:`controllers.sysid`), on held-out recordings of the
   nominal board and of a board with dead time, play, slow motors and other contacts.

Every episode goes through :mod:`experiments.evaluation`. The tables, the picture and the
records go into ``--out`` (default: a new folder under ``outputs/``). Targets (issue "sim to
real"): at the middle level of every perturbation cmpc with adaptation keeps >= 90 % of its
nominal success on every family and on the hard boards, with falls at most nominal + 1 per 100
episodes (without adaptation beside it); a 0.5-degree tilt offset recovered within 5 s, an extra
40 ms of dead time within 10 s. CPU seconds are printed (the machine is shared); nothing is
decided by a clock.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from experiments.evaluation import (
    Setup,
    Target,
    compare,
    fmt,
    load,
    report,
    run_episode,
)

# Three levels of each perturbation (maze.perturb units): mild, middle, strong.
LEVELS: dict[str, tuple] = {
    "tilt_offset_deg": ((0.25, 0.25), (0.5, 0.5), (1.0, 1.0)),  # deg on each axis
    "actuator_delay_s": (0.02, 0.04, 0.08),  # s of extra dead time
    "backlash_deg": (0.1, 0.2, 0.4),  # deg of play
    "tilt_rate_scale": (0.75, 0.5, 0.25),  # x the actuator's rate limits
    "plate_warp_mm": (0.1, 0.3, 0.6),  # mm peak height of the plate's hills (warp_seed 0)
    "friction_scale": (2.0, 4.0, 8.0),  # x the ball's friction (rolling resistance)
    "restitution_scale": (1.5, 2.0, 3.0),  # x the ball's restitution (0.3 nominal, capped at 1)
    "ball_radius_scale": (1.01, 1.02, 1.04),  # x the ball's radius
    "ball_mass_scale": (1.1, 1.25, 1.5),  # x the ball's mass
    "obs_delay_steps": (1, 2, 4),  # control steps of camera latency
    "obs_noise_m": (0.0001, 0.0002, 0.0005),  # m, std of the seen position per axis
}
UNITS = {"tilt_offset_deg": "deg", "actuator_delay_s": "s", "backlash_deg": "deg",
         "tilt_rate_scale": "x", "plate_warp_mm": "mm", "friction_scale": "x",
         "restitution_scale": "x", "ball_radius_scale": "x", "ball_mass_scale": "x",
         "obs_delay_steps": "steps", "obs_noise_m": "m"}
LEVEL_NAMES = ("low", "middle", "high")
MIDDLE = 1

# The controllers compared: label -> (controller name, parameters).
# Both cmpc variants predict with the identified model (controllers.sysid), so that the two
# differ by the adaptation alone.
CONTROLLERS: dict[str, tuple[str, dict]] = {
    "cmpc-id+adapt": ("cmpc", {"adapt": True, "model_fit": "identified"}),
    "cmpc-id": ("cmpc", {"model_fit": "identified"}),
    "mpc": ("mpc", {}),
    "ddpg": ("ddpg", {}),
    # the same task trained with randomised physics (the low levels of several perturbations,
    # docs/sim2real.md), measured at levels it never saw
    "ddpg-dr": ("ddpg", {"checkpoint": "checkpoints/ddpg_track_dr.pt"}),
}
ADAPTIVE, PLAIN = "cmpc-id+adapt", "cmpc-id"
MODEL_FIT = "identified"  # the cmpc model of the recovery test
QUICK_LAYOUTS = ("mazes/backtracker-15x15", "rooms/2x2-door1.2d", "cells/braid-c5mm-w2.0d")

# Step changes of the recovery test: key -> value (the targets' two, then the others).
STEPS: dict[str, object] = {
    "tilt_offset_deg": (0.5, 0.0), "actuator_delay_s": 0.04, "backlash_deg": 0.2,
    "tilt_rate_scale": 0.5, "friction_scale": 4.0, "restitution_scale": 2.0,
    "ball_mass_scale": 1.25,
}
RECOVERY_TARGETS = {"tilt_offset_deg": 5.0, "actuator_delay_s": 10.0}  # s
CHANGE_S = 3.0  # s into the run when the parameter steps
WINDOW_S = 2.0  # s: the tracking error's RMS window
HOLD_S = 3.0  # s: how long it must stay back to count as recovered
RECOVERED = 1.2  # x the nominal run's tracking error at the same time


def level_perturb(key: str, level: int) -> dict:
    """The ``perturb`` dict of one perturbation at one level (0, 1, 2)."""
    out = {key: LEVELS[key][level]}
    if key == "plate_warp_mm":
        out["warp_seed"] = 0
    return out


def level_text(key: str, level: int) -> str:
    v = LEVELS[key][level]
    if isinstance(v, tuple):
        v = v[0]
    return f"{v:g} {UNITS[key]}"


def _setups(controllers, keys, levels) -> tuple[list[Setup], dict[str, tuple]]:
    setups, meta = [], {}
    for c in controllers:
        name, params = CONTROLLERS[c]
        label = f"{c} | nominal"
        setups.append(Setup(name, "convex", controller_params=dict(params), label=label))
        meta[label] = (c, None, None)
        for key in keys:
            for lv in levels:
                label = f"{c} | {key} {LEVEL_NAMES[lv]}"
                setups.append(Setup(name, "convex", controller_params=dict(params),
                                    env={"perturb": level_perturb(key, lv)}, label=label))
                meta[label] = (c, key, lv)
    return setups, meta


def _ratio(a, b) -> float | None:
    if a is None or b is None:
        return None
    return a / b if b > 0 else (1.0 if a == 0 else math.inf)


def relative_rows(results: dict, meta: dict, family: str | None = None) -> list[dict]:
    """One row per (controller, perturbation, level): its summary beside the nominal one."""
    rows = []
    nominal = {}
    for label, ev in results.items():
        c, key, _ = meta[label]
        if key is None:
            nominal[c] = ev.where(family=family).summary if family else ev.summary
    for label, ev in results.items():
        c, key, lv = meta[label]
        s = ev.where(family=family).summary if family else ev.summary
        n = nominal[c]
        rows.append({
            "controller": c, "perturbation": key or "nominal",
            "level": "-" if key is None else LEVEL_NAMES[lv],
            "value": "-" if key is None else level_text(key, lv),
            "episodes": s["episodes"], "success": s["success_rate"], "falls": s["falls"],
            "pace": s["median_pace_mps"], "hits_per_m": s["hits_per_m"],
            "success_rel": _ratio(s["success_rate"], n["success_rate"]),
            "falls_nominal": n["falls"],
            "pace_rel": _ratio(s["median_pace_mps"], n["median_pace_mps"]),
            "hits_rel": _ratio(s["hits_per_m"], n["hits_per_m"]),
        })
    return rows


def rows_table(rows: list[dict], title: str) -> str:
    cols = (("controller", "controller", "s"), ("perturbation", "perturbation", "s"),
            ("value", "level", "s"), ("episodes", "n", "d"), ("success", "success", ".0%"),
            ("success_rel", "x nom", ".2f"), ("falls", "falls", "d"),
            ("falls_nominal", "nom falls", "d"), ("pace", "pace", ".3f"),
            ("pace_rel", "x nom", ".2f"), ("hits_per_m", "hits/m", ".1f"),
            ("hits_rel", "x nom", ".2f"))
    def cell(v, f):
        if f == "s":
            return v
        return "inf" if isinstance(v, float) and v == math.inf else fmt(v, f)

    cells = [[cell(r[k], f) for k, _, f in cols] for r in rows]
    widths = [max(len(h), *(len(str(c[j])) for c in cells)) for j, (_, h, _) in enumerate(cols)]
    lines = [title, "  " + " ".join(f"{h:>{w}}" for (_, h, _), w in zip(cols, widths,
                                                                       strict=True))]
    for c in cells:
        lines.append("  " + " ".join(f"{str(v):>{w}}" for v, w in zip(c, widths, strict=True)))
    return "\n".join(lines)


def picture(rows: list[dict], keys, controllers, path: Path) -> None:
    """Success against level, one panel per perturbation, a line per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(keys)
    cols = min(4, n)
    fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(3.2 * cols,
                                                                      2.6 * ((n + cols - 1)
                                                                             // cols)),
                             squeeze=False, sharey=True)
    markers = "osD^vP"
    for ax, key in zip(axes.ravel(), keys, strict=False):
        for i, c in enumerate(controllers):
            nom = [r for r in rows if r["controller"] == c and r["perturbation"] == "nominal"]
            pts = [(LEVEL_NAMES.index(r["level"]) + 1, r["success"]) for r in rows
                   if r["controller"] == c and r["perturbation"] == key]
            if not pts:
                continue
            xs, ys = zip(*sorted([(0, nom[0]["success"])] + pts), strict=True)
            dodge = (i - (len(controllers) - 1) / 2) * 0.07  # lines that agree stay visible
            ax.plot(np.asarray(xs) + dodge, ys, marker=markers[i % len(markers)], ms=4,
                    lw=1.2, label=c)
        ax.set_xticks(range(4), ["nominal"] + [level_text(key, i) for i in range(3)],
                      fontsize=7)
        ax.set_title(key, fontsize=9)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("success")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    fig.suptitle("Success against the level of each perturbation", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------- recovery
def slalom_board(passes: int = 9):
    """A 0.3 m square board of ``passes`` lanes 3 cm wide, joined at alternate ends (a
    serpentine of about 2.5 m for 9), with no holes, and its course along the lanes' middles: a
    long route whose tracking error is the controller's alone."""
    from maze import Maze

    size, thick, gap = 0.3, 0.003, 0.035
    lane = (size - (passes - 1) * thick) / passes
    x0 = -size / 2
    walls, pts = [], []
    for i in range(passes):
        cx = x0 + i * (lane + thick) + lane / 2
        y = size / 2 - gap / 2
        pts += [(cx, -y), (cx, y)] if i % 2 == 0 else [(cx, y), (cx, -y)]
        if i < passes - 1:
            wx = x0 + (i + 1) * lane + i * thick
            # Open at the top after an upward lane, at the bottom after a downward one.
            y0, y1 = (-size / 2, size / 2 - gap) if i % 2 == 0 else (-size / 2 + gap, size / 2)
            walls.append((wx, y0, wx + thick, y1))
    return Maze.from_geometry(size=(size, size), walls=walls, holes=[], course=pts,
                              name="slalom")


class TrackingProbe:
    """A low level wrapped so that its tracking error is recorded: each step the distance of
    the seen ball from where the last reference wanted it now."""

    def __init__(self, low) -> None:
        self.low = low
        self.errors: list[float] = []
        self._want = None
        self.h = getattr(low, "h", 30)

    def reset(self, obs) -> None:
        self.low.reset(obs)
        self.errors, self._want = [], None

    def act(self, obs, target_xy, reference=None):
        ball = np.asarray(obs["achieved_goal"], dtype=float)[:2]
        if self._want is not None:
            self.errors.append(float(np.hypot(*(ball - self._want))))
        self._want = None if reference is None else np.asarray(reference.pos[0], float)
        return self.low.act(obs, target_xy, reference=reference)

    def __getattr__(self, name):  # lag_at, set_geometry, counters: the low level's own
        return getattr(self.low, name)


def _step_change_env(env, at_step: int, perturb: dict | None):
    import gymnasium as gym

    class StepChange(gym.Wrapper):
        """Applies ``perturb`` (``env.perturb_now``) after ``at_step`` steps of an episode."""

        def reset(self, **kwargs):
            self._n = 0
            return self.env.reset(**kwargs)

        def step(self, action):
            self._n += 1
            if perturb is not None and self._n == at_step:
                self.env.unwrapped.perturb_now(perturb)
            return self.env.step(action)

    return StepChange(env)


def tracking_run(adapt: bool, perturb: dict | None, seed: int = 0, passes: int = 9,
                 low=None) -> tuple[np.ndarray, dict]:
    """cmpc on the slalom course, with a step change at :data:`CHANGE_S`; the per-step tracking
    errors (m) and the episode's record."""
    import gymnasium as gym

    import maze  # noqa: F401
    from controllers import PlanFollower, make_controller
    from experiments.evaluation import build_graph

    m = slalom_board(passes)
    env = gym.make("Labyrinth-v0", maze=m, max_episode_steps=6000)
    try:
        if low is None:
            low = make_controller("cmpc", env=env, adapt=adapt, model_fit=MODEL_FIT)
        probe = TrackingProbe(low)
        graph = build_graph("course", m, env.unwrapped.board.ball.radius)
        wrapped = _step_change_env(env, int(round(CHANGE_S / env.unwrapped.dt)), perturb)
        follower = PlanFollower(maze=m, planner=graph, low=probe, env=env, seed=seed)
        start, goal = m.course[0], m.course[-1]
        epi = run_episode(wrapped, follower, {"start": start, "goal": goal}, seed=seed)
        return np.asarray(probe.errors), epi.record
    finally:
        env.close()


def moving_rms(errors: np.ndarray, window: int) -> np.ndarray:
    """RMS over the last ``window`` steps, for the windows ending at steps ``window .. T``."""
    c = np.concatenate([[0.0], np.cumsum(np.asarray(errors, dtype=float) ** 2)])
    return np.sqrt((c[window:] - c[:-window]) / window)


def recovery_time(errors: np.ndarray, nominal: np.ndarray, dt: float) -> float | None:
    """Seconds from the change until the tracking error is back: its RMS over the last
    :data:`WINDOW_S` is within :data:`RECOVERED` x the nominal run's at the same time, and stays
    so for :data:`HOLD_S`; None when it never is (within the run)."""
    w, hold = int(round(WINDOW_S / dt)), int(round(HOLD_S / dt))
    k0 = int(round(CHANGE_S / dt))
    a, b = moving_rms(errors, w), moving_rms(nominal, w)
    n = min(len(a), len(b))
    ok = a[:n] <= RECOVERED * b[:n]  # ok[i]: the window ending at step i + w
    for i in range(max(k0 - w, 0), n - hold + 1):
        if ok[i:i + hold].all():
            return max((i + w - k0) * dt, 0.0)
    return None


def recovery(keys=None, seed: int = 0, passes: int = 9) -> list[dict]:
    """Recovery time after a step change of each parameter, cmpc with and without adaptation
    (each against its own run without the change)."""
    import gymnasium as gym

    from controllers import make_controller

    out = []
    keys = list(STEPS) if keys is None else list(keys)
    for adapt in (True, False):
        env = gym.make("Labyrinth-v0", maze=slalom_board(passes))
        low = make_controller("cmpc", env=env, adapt=adapt, model_fit=MODEL_FIT)
        dt = env.unwrapped.dt
        env.close()
        base, _ = tracking_run(adapt, None, seed, passes, low=low)
        k0 = int(round(CHANGE_S / dt))
        for key in keys:
            value = STEPS[key]
            errors, rec = tracking_run(adapt, {key: value}, seed, passes, low=low)
            a, b = moving_rms(errors, int(WINDOW_S / dt)), moving_rms(base, int(WINDOW_S / dt))
            n = min(len(a), len(b))
            late = a[k0:n] / np.maximum(b[k0:n], 1e-9)
            out.append({"adapt": adapt, "key": key, "value": value,
                        "recovery_s": recovery_time(errors, base, dt),
                        "nominal_rms_mm": float(np.sqrt(np.mean(base[k0:] ** 2))) * 1e3,
                        "rms_after_mm": float(np.sqrt(np.mean(errors[k0:] ** 2))) * 1e3,
                        "median_ratio_after": float(np.median(late)) if len(late) else None,
                        "run_s": len(errors) * dt, "success": rec["success"],
                        "reason": rec["reason"], "estimate": _estimate(low)})
    return out


def _estimate(low) -> dict | None:
    ad = getattr(low, "adaptation", None)
    if ad is None:
        return None
    return {"delay_steps": int(ad.delay), "offset_deg": [round(float(v), 3) for v in
                                                         ad.offset_deg]}


# --------------------------------------------------------------------------- model
MODEL_PERTURB = {"actuator_delay_s": 0.04, "backlash_deg": 0.2, "tilt_rate_scale": 0.5,
                 "friction_scale": 4.0, "restitution_scale": 2.0}


def model_errors(n_commands: int = 400, seed: int = 11) -> list[dict]:
    """One-second prediction errors of the least-squares model and of the identified model,
    identified and tested on the nominal board and on a perturbed one (:data:`MODEL_PERTURB`).
    """
    from controllers import sysid
    from controllers.base import Physics
    from controllers.dynamics import SamplePlan, collect, load_or_collect
    from controllers.mpc import identify
    from maze.layout import Maze
    from maze.perturb import Perturbation

    ph = Physics.default()
    geometry = Maze.named("open").geometry
    test_plan = SamplePlan(n_commands=n_commands, hold_steps=20, max_tilt_deg=5.0, seed=seed)
    rows = []
    for name, perturb in (("nominal", None), ("perturbed", MODEL_PERTURB)):
        values = None if perturb is None else Perturbation.of(perturb).sample(
            np.random.default_rng(0))
        train = (load_or_collect(ph, SamplePlan()) if values is None else
                 collect(ph, SamplePlan(n_commands=600, seed=seed + 1), perturb=values))
        test = collect(ph, test_plan, perturb=values)
        lin = identify(train)
        board = sysid.identify_board(train, ph.radius, geometry)
        before = sysid.prediction_error(test, linear=lin)
        after = sysid.prediction_error(test, model=board, geometry=geometry)
        for label, r in (("least squares (today)", before), ("identified", after)):
            e, w = r["error"], r["wall"]
            rows.append({"board": name, "model": label, "windows": int(len(e)),
                         "median_mm": float(np.median(e)) * 1e3,
                         "p90_mm": float(np.percentile(e, 90)) * 1e3,
                         "wall_windows": int(w.sum()),
                         "identified": None if label != "identified" else _params(board)})
    return rows


def _params(board) -> dict:
    a, b = board.actuator, board.ball
    return {"delay_steps": a.delay, "backlash_deg": round(math.degrees(a.backlash), 3),
            "kp": round(a.kp, 1), "max_rate": round(a.max_rate, 3),
            "lift_speed": round(a.lift_speed, 3), "gain": round(b.gain, 3),
            "rolling": round(b.rolling, 4), "restitution": round(b.restitution, 3)}


# --------------------------------------------------------------------------- running
def _records(setups: list[Setup], kwargs: dict) -> dict[str, list[dict]]:
    return {name: ev.records for name, ev in compare(setups, **kwargs).items()}


def compare_jobs(setups: list[Setup], jobs: int = 1, **kwargs) -> dict:
    """:func:`experiments.evaluation.compare` over ``jobs`` processes (setups dealt out in
    turn): the same episodes and records as one process, in the setups' order."""
    from experiments.evaluation import Evaluation

    if jobs <= 1 or len(setups) < 2:
        return compare(setups, **kwargs)
    import multiprocessing

    groups = [setups[i::jobs] for i in range(jobs)]
    with multiprocessing.get_context("fork").Pool(jobs) as pool:
        parts = pool.starmap(_records, [(g, kwargs) for g in groups if g])
    records = {k: v for part in parts for k, v in part.items()}
    return {s.name: Evaluation(s.name, records[s.name]) for s in setups}


# --------------------------------------------------------------------------- main
def _families(results: dict) -> list[str]:
    fams: list[str] = []
    for ev in results.values():
        for r in ev.records:
            if r.get("family") not in fams:
                fams.append(r.get("family"))
    return fams


def _layouts(args) -> list:
    from experiments.evaluation import resolve_layouts
    from maze import suite

    if args.layouts:
        return resolve_layouts(args.layouts.split(","))
    if args.quick:
        return resolve_layouts(list(QUICK_LAYOUTS))
    out = resolve_layouts(suite.families(), quick=True)
    if "hard" not in suite.families():
        try:
            from maze import Maze

            out.append(Maze.named("wooden_hard"))
        except (ValueError, KeyError):
            pass
    return out


def middle_targets(rows_by_family: dict[str, list[dict]]) -> list[Target]:
    """The robustness target per family, for cmpc with adaptation (without beside it)."""
    out = []
    for fam, rows in rows_by_family.items():
        for c in (ADAPTIVE, PLAIN):
            mid = [r for r in rows if r["controller"] == c and r["level"] == "middle"]
            nom = [r for r in rows if r["controller"] == c and r["perturbation"] == "nominal"]
            if not mid or not nom:
                continue
            n = nom[0]
            bad = []
            for r in mid:
                keep = r["success"] >= 0.9 * n["success"] - 1e-9
                fall_rate = r["falls"] / max(r["episodes"], 1)
                nom_rate = n["falls"] / max(n["episodes"], 1)
                falls_ok = fall_rate <= nom_rate + 0.01 + 1e-9
                if not (keep and falls_ok):
                    bad.append(f"{r['perturbation']} {r['success']:.0%}/{r['falls']} falls")
            detail = (f"nominal {n['success']:.0%} ({n['episodes']} episodes, {n['falls']} "
                      f"falls); " + ("all middle levels hold" if not bad else
                                     "misses: " + ", ".join(bad)))
            label = (f"{c}: middle levels keep >= 90 % of nominal success, falls <= nominal + "
                     f"1/100 on {fam}")
            out.append(Target(label, not bad if c == ADAPTIVE else None, detail))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bench sim2real",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="three layouts, the middle level, cmpc with and without adaptation "
                             "and mpc; the two target step changes; a few minutes")
    parser.add_argument("--out", default=None, help="folder for the tables, the picture and "
                        "the records (default: a new folder under outputs/)")
    parser.add_argument("--controllers", default=None,
                        help=f"comma-separated, of {', '.join(CONTROLLERS)}")
    parser.add_argument("--perturbations", default=None,
                        help=f"comma-separated, of {', '.join(LEVELS)}")
    parser.add_argument("--levels", default=None, help="comma-separated of low, middle, high")
    parser.add_argument("--layouts", default=None, help="comma-separated layouts or families")
    parser.add_argument("--seeds", type=int, default=1, help="seeds per layout")
    parser.add_argument("--jobs", type=int, default=1, help="processes for the episodes")
    parser.add_argument("--no-course", action="store_true", help="leave out the course runs")
    parser.add_argument("--no-robustness", action="store_true")
    parser.add_argument("--no-recovery", action="store_true")
    parser.add_argument("--no-model", action="store_true")
    parser.add_argument("--replot", default=None, metavar="DIR",
                        help="draw the picture again from DIR/results.json of an earlier run "
                             "(into --out, default DIR) and stop")
    args = parser.parse_args(argv)
    if args.replot:
        blob = json.loads((Path(args.replot) / "results.json").read_text())
        rows = blob["robustness"]["all"]
        names = list(dict.fromkeys(r["controller"] for r in rows))
        keys = [k for k in blob["levels"] if any(r["perturbation"] == k for r in rows)]
        target = Path(args.out or args.replot)
        target.mkdir(parents=True, exist_ok=True)
        picture(rows, keys, names, target / "success_vs_level.png")
        print(f"picture: {target / 'success_vs_level.png'}")
        return 0

    controllers = (args.controllers.split(",") if args.controllers else
                   [ADAPTIVE, PLAIN, "mpc"] if args.quick else list(CONTROLLERS))
    keys = args.perturbations.split(",") if args.perturbations else list(LEVELS)
    levels = ([LEVEL_NAMES.index(v) for v in args.levels.split(",")] if args.levels else
              [MIDDLE] if args.quick else [0, 1, 2])
    for c in controllers:
        if c not in CONTROLLERS:
            parser.error(f"unknown controller {c!r}; known: {', '.join(CONTROLLERS)}")
    for k in keys:
        if k not in LEVELS:
            parser.error(f"unknown perturbation {k!r}; known: {', '.join(LEVELS)}")
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="sim2real-",
                                                                dir=_outputs()))
    out.mkdir(parents=True, exist_ok=True)
    print(f"sim2real benchmark ({'quick' if args.quick else 'full'}); {load()}; out {out}")
    t_all = _cpu()
    targets: list[Target] = []
    blob: dict = {"levels": {k: LEVELS[k] for k in keys}}

    if not args.no_robustness:
        layouts = _layouts(args)
        setups, meta = _setups(controllers, keys, levels)
        t0 = _cpu()
        print(f"robustness: {len(setups)} setups x {len(layouts)} layouts x {args.seeds} seeds")
        results = compare_jobs(setups, args.jobs, layouts=layouts, seeds=range(args.seeds))
        by_family = {fam: relative_rows(results, meta, fam) for fam in _families(results)}
        text = [rows_table(relative_rows(results, meta), "all layouts")]
        text += [rows_table(rows, f"family {fam}") for fam, rows in by_family.items()]
        course_rows = []
        if not args.no_course:  # the nominal and the middle levels
            keep = [s for s in setups if meta[s.name][2] in (None, MIDDLE)]
            course = compare_jobs(keep, args.jobs, layouts=layouts, seeds=range(args.seeds),
                                  course=True)
            if any(ev.records for ev in course.values()):
                course_rows = relative_rows(course, meta)
                text.append(rows_table(course_rows, "course runs (+planner=course)"))
        print("\n\n".join(text))
        print(f"robustness CPU {_cpu() - t0:.0f} s")
        (out / "robustness.txt").write_text("\n\n".join(text) + "\n")
        picture(relative_rows(results, meta), keys, controllers, out / "success_vs_level.png")
        print(f"picture: {out / 'success_vs_level.png'}")
        targets += middle_targets(by_family)
        blob["robustness"] = {"all": relative_rows(results, meta), "families": by_family,
                              "course": course_rows}
        blob["records"] = {k: v.records for k, v in results.items()}

    if not args.no_recovery:
        t0 = _cpu()
        rec_keys = list(RECOVERY_TARGETS) if args.quick else list(STEPS)
        rows = recovery(rec_keys)
        print("\nrecovery after a step change 3 s into a run (cmpc on a 2.5 m serpentine; the "
              "tracking error's 2-s RMS back within 1.2 x the unchanged run's, held 3 s)")
        print(f"  {'parameter':<18} {'step':>10} {'adapt':>6} {'recovery_s':>10} "
              f"{'nominal_mm':>10} {'after_mm':>8} {'x nom':>6} {'run_s':>6}  estimate")
        for r in rows:
            print(f"  {r['key']:<18} {str(r['value']):>10} {str(r['adapt']):>6} "
                  f"{fmt(r['recovery_s'], '.1f'):>10} {r['nominal_rms_mm']:>10.2f} "
                  f"{fmt(r['rms_after_mm'], '.2f'):>8} {fmt(r['median_ratio_after'], '.2f'):>6}"
                  f" {r['run_s']:>6.1f}  {r['estimate']}")
        print(f"recovery CPU {_cpu() - t0:.0f} s")
        for key, limit in RECOVERY_TARGETS.items():
            r = [x for x in rows if x["adapt"] and x["key"] == key][0]
            plain = [x for x in rows if not x["adapt"] and x["key"] == key][0]
            ok = r["recovery_s"] is not None and r["recovery_s"] <= limit
            targets.append(Target(f"{ADAPTIVE} recovers from {key}={r['value']} within "
                                  f"{limit:g} s", ok,
                                  f"{fmt(r['recovery_s'], '.1f')} s (without adaptation: "
                                  f"{fmt(plain['recovery_s'], '.1f')} s)"))
        blob["recovery"] = rows

    if not args.no_model:
        t0 = _cpu()
        rows = model_errors(200 if args.quick else 400)
        print("\none-second open-loop prediction error (held-out random commands of up to "
              "5 deg, changed every 0.2 s)")
        for r in rows:
            print(f"  {r['board']:<9} {r['model']:<22} median {r['median_mm']:6.2f} mm  p90 "
                  f"{r['p90_mm']:6.2f} mm  ({r['windows']} windows)"
                  + (f"  {r['identified']}" if r["identified"] else ""))
        print(f"model CPU {_cpu() - t0:.0f} s")
        for board in ("nominal", "perturbed"):
            a, b = (next(r for r in rows if r["board"] == board and r["model"] == m)
                    for m in ("least squares (today)", "identified"))
            targets.append(Target(f"identified model beats least squares on the {board} board "
                                  f"(1 s error)", b["median_mm"] < a["median_mm"],
                                  f"{a['median_mm']:.2f} -> {b['median_mm']:.2f} mm median"))
        blob["model"] = rows

    print(f"\ntotal CPU {_cpu() - t_all:.0f} s; {load()}")
    report(targets)
    tmp = out / f".results.{os.getpid()}.json"
    tmp.write_text(json.dumps(blob, indent=1, default=_json))
    os.replace(tmp, out / "results.json")
    return 0


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the ``--jobs`` workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _outputs() -> str:
    path = Path("outputs")
    path.mkdir(exist_ok=True)
    return str(path)


def _json(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
