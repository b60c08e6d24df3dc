"""Benchmark of the low level: ``python -m experiments.bench control [--quick] [--families ...]
[--controllers cmpc,mpc,pid] [--seeds 5] [--course-boards wooden] [--course-episodes 20]
[--before] [--hard-episodes 10] [--before-episodes 10] [--wooden-episodes 20] [--trajectory]
[--no-suite] [--checkpoint policy.pt]``.

On the generalisation suite (:mod:`maze.suite`, never tuned on), each layout from its start to its
goal (the start placed by hand: moved by up to 1 mm), with the env's default time limit, for each
controller behind one planner (the same plan for all of them), over several seeds:

- per family and overall: success, success within 3 s per metre of route + 10 s, falls into
  holes, wall hits per metre, median time to goal, median pace, mean speed on paths longer than
  1 m, median arrival speed; the headline success and pace as IQM with a 95 % stratified
  bootstrap interval across seeds (:mod:`experiments.stats`);
- the constrained MPC's time per step (CPU of its thread, and wall clock) and solver fallbacks;
- course runs on boards with a course (``+planner=course``): finished, holes, median pace
  against the real-board record (14.48 s on a course of about 1.9 m).

Every episode goes through :mod:`experiments.evaluation` (one loop, one summary). Targets:
cmpc + convex >= 98 % success within the budget, 0 falls, p99 CPU time per step < 5 ms; the
wooden course >= 95 % finished with 0 holes; with ``--controllers ddpg`` the learned low level
against the MPC of the same run (>= 95 % success, 0 falls, median arrival <= 2 cm/s, wall hits
no more than the MPC's); ``--checkpoint`` gives it another policy than its shipped one.

The safe corridor and the racing line (docs/control.md, "Inside the corridor"), against the
low level as it was before them (``cmpc before``: the taut plan at its speed profile, the
nearest-obstacle rows; ``--before`` adds it to the suite too), in the same run:

- the hard boards (``hard`` family): ``--hard-episodes`` course runs of each board and as many
  runs from start to goal behind ``convex``; the tuning boards and the three held-out ones
  (``meta["holdout"]``, never tuned on) reported apart. Targets: >= 95 % finished, 0 falls,
  median pace >= 0.13 m/s (the real-board record's; stretch 0.16), both ways;
- ``wooden`` and ``wooden_easy`` behind ``convex``, ``--wooden-episodes`` each: 0 falls;
- the suite (with ``--before``): every family >= 98 % within 3 s per metre + 10 s, mean pace
  >= 0.2 m/s on paths > 1 m, wall hits per metre <= half of ``cmpc before``'s;
- ``--trajectory``: the racing line's formulations and solvers on the hard tuning boards' courses
  (CPU seconds, the line's time, re-optimisation from a displaced ball), the low level's
  cross-track error per speed; targets: a whole course <= 2 s, re-optimisation <= 50 ms CPU.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from experiments import stats
from experiments.evaluation import (
    Setup,
    Target,
    compare,
    fmt,
    load,
    paired_time_ratio,
    report,
    summarize,
    table,
)

RECORD_S, RECORD_M = 14.48, 1.9  # the best learned player on the real board: time, course length
BASELINES = ("cmpc", "mpc", "pid")
BEFORE = {"use_corridor": False, "racing_line": False}  # the follower before corridors
PACE, STRETCH = 0.13, 0.16  # m/s: the hard boards' pace target (the record's) and its stretch

COURSE_COLUMNS = (("episodes", "n", "d"), ("course_finished", "finished", ".0%"),
                  ("falls", "holes", "d"), ("hits_per_m", "hits/m", ".1f"),
                  ("median_time_to_goal_s", "med_t_s", ".2f"), ("median_pace_mps", "pace", ".3f"))


def _setups(controllers, planner: str | None, checkpoint: str | None = None) -> list[Setup]:
    """A setup per controller behind ``planner``; ``checkpoint``: the ddpg controller's policy
    (default its shipped one)."""
    return [Setup(controller=c, planner=planner,
                  controller_params={"checkpoint": checkpoint} if c == "ddpg" and checkpoint
                  else {}) for c in controllers]


def suite_targets(results: dict, planner: str) -> list[Target]:
    """The suite targets of the low levels present in ``results``."""
    out: list[Target] = []
    cm = results.get(f"cmpc + {planner}")
    if cm is not None:
        s = cm.summary
        st = cm.controllers["low"].solve_time_stats if cm.controllers.get("low") else None
        out += [Target("cmpc: success within 3 s/m + 10 s >= 98 %",
                       s["success_in_budget"] >= 0.98, f"{s['success_in_budget']:.1%}"),
                Target("cmpc: 0 falls", s["falls"] == 0, str(s["falls"]))]
        if st is not None:
            out.append(Target("cmpc: p99 CPU time per step < 5 ms", st["cpu_p99_s"] < 0.005,
                              f"{st['cpu_p99_s'] * 1e3:.2f} ms"))
        mazes = cm.where(family="mazes").summary
        if mazes["mean_speed_long_mps"] is not None:
            out.append(Target("cmpc: mean speed >= 0.2 m/s on paths > 1 m (mazes)",
                              mazes["mean_speed_long_mps"] >= 0.2,
                              f"{mazes['mean_speed_long_mps']:.3f} m/s over "
                              f"{mazes['long_episodes']} episodes"))
    dd = results.get(f"ddpg + {planner}")
    if dd is not None:
        s = dd.summary
        out += [Target("ddpg: success within 3 s/m + 10 s >= 95 %",
                       s["success_in_budget"] >= 0.95, f"{s['success_in_budget']:.1%}"),
                Target("ddpg: 0 falls", s["falls"] == 0, str(s["falls"])),
                Target("ddpg: median arrival <= 2 cm/s", s["median_arrival_speed_mps"]
                       is not None and s["median_arrival_speed_mps"] <= 0.02,
                       fmt(s["median_arrival_speed_mps"], ".3f"))]
        if cm is not None:
            c = cm.summary
            out.append(Target("ddpg: wall hits per metre <= cmpc's",
                              s["hits_per_m"] <= c["hits_per_m"],
                              f"{s['hits_per_m']:.2f} vs {c['hits_per_m']:.2f}"))
            ratio, n = paired_time_ratio(dd.records, cm.records)
            out.append(Target("ddpg: median time <= cmpc's (episodes both finish)",
                              None if ratio is None else ratio <= 1.0,
                              "-" if ratio is None else f"{ratio:.2f} on {n} episodes"))
    return out


def corridor_suite_targets(results: dict, planner: str, families: list[str]) -> list[Target]:
    """Per family: success within the budget >= 98 %; mean pace on long paths >= 0.2 m/s;
    wall hits per metre <= half of ``cmpc before``'s (when it ran)."""
    cm, before = results.get(f"cmpc + {planner}"), results.get("cmpc before")
    if cm is None:
        return []
    out = []
    for fam in families:
        s = cm.where(family=fam).summary
        out.append(Target(f"cmpc {fam}: success within 3 s/m + 10 s >= 98 %",
                          s["success_in_budget"] >= 0.98, f"{s['success_in_budget']:.1%}"))
    s = cm.summary
    if s["mean_speed_long_mps"] is not None:
        out.append(Target("cmpc: mean pace >= 0.2 m/s on paths > 1 m (all families)",
                          s["mean_speed_long_mps"] >= 0.2,
                          f"{s['mean_speed_long_mps']:.3f} m/s over {s['long_episodes']}"))
    if before is not None:
        b = before.summary
        out.append(Target("cmpc: wall hits per metre <= half of cmpc before's",
                          s["hits_per_m"] <= 0.5 * b["hits_per_m"],
                          f"{s['hits_per_m']:.2f} vs {b['hits_per_m']:.2f} /m"))
        ratio, n = paired_time_ratio(cm.records, before.records)
        out.append(Target("cmpc against cmpc before: median time ratio (both finish)", None,
                          "-" if ratio is None else f"{ratio:.2f} on {n} episodes"))
    return out


def print_suite(results: dict, families: list[str], seeds: int) -> None:
    """Per family and overall: one row per setup; the headline intervals."""
    for fam in families:
        rows = {name: r.where(family=fam).summary for name, r in results.items()}
        print(table(rows, title=f"family {fam}"))
    print(table({name: r.summary for name, r in results.items()}, title="overall"))
    if seeds > 1:
        print(f"headline over {seeds} seeds x {len(families)} families (per seed and family "
              f"the mean; mean and IQM with 95 % stratified-bootstrap CIs across seeds)")
        for name, r in results.items():
            mean = r.interval("in_budget", stratum="family", statistic=stats.mean)
            iqm = r.interval("in_budget", stratum="family")
            pace = r.interval("pace_mps", stratum="family")
            print(f"  {name:<20} success in budget: mean {mean.format(percent=True):>16}, IQM "
                  f"{iqm.format(percent=True):>16}; pace IQM {pace.format('.3f')} m/s")
    for name, r in results.items():
        failed = r.summary["failures"]
        if failed:
            shown = "; ".join(failed[:12]) + (f"; ... {len(failed) - 12} more"
                                              if len(failed) > 12 else "")
            print(f"  {name} failures ({len(failed)}): {shown}")


def course_runs(controllers, boards: list[str], episodes: int, checkpoint: str | None = None
                ) -> tuple[dict, list[Target]]:
    """``episodes`` course runs of each controller on each board (start placed by hand); a
    suite family (``hard``) stands for its boards. With ``ddpg`` beside ``cmpc``: the learned
    level's targets on them (>= 90 % finished, 0 falls, median pace >= cmpc's)."""
    from experiments.evaluation import resolve_layouts

    mazes = resolve_layouts(boards)
    boards = [m.name for m in mazes if m.course is not None]
    results = compare(_setups(controllers, "course", checkpoint), layouts=mazes,
                      seeds=range(episodes),
                      course=True)
    record_pace = RECORD_M / RECORD_S
    print(f"\ncourse runs (+planner=course), {episodes} episodes each; the real-board record: "
          f"{RECORD_S} s on ~{RECORD_M} m = {record_pace:.3f} m/s")
    checks = []
    for board in boards:
        rows = {name: r.where(layout=board).summary for name, r in results.items()}
        print(table(rows, COURSE_COLUMNS, title=f"board {board}"))
        s = results.get("cmpc + course")
        if s is not None:
            s = s.where(layout=board).summary
            checks += [Target(f"{board} course: >= 95 % finished", (s["course_finished"] or 0)
                              >= 0.95, fmt(s["course_finished"], ".0%")),
                       Target(f"{board} course: 0 holes", s["falls"] == 0, str(s["falls"]))]
            if s["median_pace_mps"] is not None:
                checks.append(Target(f"{board} course: pace vs the record's", None,
                                     f"{s['median_pace_mps'] / record_pace:.2f} x"))
    dd, cm = results.get("ddpg + course"), results.get("cmpc + course")
    if dd is not None:
        d = dd.summary
        checks += [Target("ddpg courses: >= 90 % finished", (d["course_finished"] or 0) >= 0.9,
                          fmt(d["course_finished"], ".0%")),
                   Target("ddpg courses: 0 falls", d["falls"] == 0, str(d["falls"]))]
        if cm is not None:
            c = cm.summary
            ok = None if c["median_pace_mps"] is None else (
                d["median_pace_mps"] is not None and d["median_pace_mps"] >= c["median_pace_mps"])
            checks.append(Target("ddpg courses: median pace >= cmpc's", ok,
                                 f"{fmt(d['median_pace_mps'], '.3f')} vs "
                                 f"{fmt(c['median_pace_mps'], '.3f')} m/s"))
    return results, checks


def _holdout(results: dict) -> dict[str, bool]:
    from maze import suite

    names = {r["layout"] for res in results.values() for r in res.records}
    return {n: bool(suite.layout(n).meta.get("holdout", False)) for n in names
            if "/" in n}


def hard_runs(episodes: int, before: int, progress=None) -> tuple[dict, list[Target]]:
    """The hard boards, course runs and start to goal behind ``convex``: the corridor's cmpc
    (``episodes`` each) against ``cmpc before`` (``before`` each); tuning and held-out boards
    apart (module docstring)."""
    new = Setup(controller="cmpc", planner="convex", label="cmpc + corridor")
    old = Setup(controller="cmpc", planner="convex", follow=BEFORE, label="cmpc before")
    runs = {}
    for mode, course in (("course", True), ("convex", False)):
        res = compare([new], layouts="hard", seeds=range(episodes), course=course,
                      progress=progress)
        if before > 0:
            res.update(compare([old], layouts="hard", seeds=range(before), course=course,
                               progress=progress))
        runs[mode] = res
    checks: list[Target] = []
    for mode, res in runs.items():
        held = _holdout(res)
        how = "course runs (+planner=course)" if mode == "course" else \
            "start to goal behind convex"
        print(f"\nhard boards, {how}: {episodes} episodes each (cmpc before: {before})")
        columns = COURSE_COLUMNS if mode == "course" else None
        for board in sorted(held, key=lambda n: (held[n], n)):
            rows = {name: r.where(layout=board).summary for name, r in res.items()}
            tag = " (held out)" if held[board] else ""
            print(table(rows, columns or COURSE_COLUMNS, title=f"{board}{tag}"))
        for part, flag in (("tuning boards", False), ("held-out boards", True)):
            rows = {}
            for name, r in res.items():
                recs = [x for x in r.records if held.get(x["layout"]) == flag]
                rows[name] = summarize(recs)
            print(table(rows, COURSE_COLUMNS if mode == "course" else
                        (("episodes", "n", "d"), ("success_rate", "finished", ".0%"),
                         ("falls", "holes", "d"), ("hits_per_m", "hits/m", ".1f"),
                         ("median_time_to_goal_s", "med_t_s", ".2f"),
                         ("median_pace_mps", "pace", ".3f")), title=f"{mode}: {part}"))
            s = rows["cmpc + corridor"]
            done = s["course_finished"] if mode == "course" else s["success_rate"]
            pace = s["median_pace_mps"]
            what = f"hard {mode} ({part})"
            checks += [Target(f"{what}: >= 95 % finished", (done or 0) >= 0.95,
                              fmt(done, ".0%")),
                       Target(f"{what}: 0 falls", s["falls"] == 0, str(s["falls"])),
                       Target(f"{what}: median pace >= {PACE} m/s (stretch {STRETCH})",
                              pace is not None and pace >= PACE,
                              "-" if pace is None else f"{pace:.3f} m/s"
                              + (" (stretch met)" if pace >= STRETCH else ""))]
            if "cmpc before" in rows:
                b = rows["cmpc before"]
                ratio = (pace / b["median_pace_mps"]) if pace and b["median_pace_mps"] else None
                b_done = b["course_finished"] if mode == "course" else b["success_rate"]
                checks.append(Target(f"{what}: against cmpc before", None,
                                     f"finished {fmt(done, '.0%')} vs {fmt(b_done, '.0%')}, "
                                     f"falls {s['falls']} vs {b['falls']}, pace ratio "
                                     f"{fmt(ratio, '.2f')}"))
    return runs, checks


def wooden_runs(episodes: int, before: int) -> tuple[dict, list[Target]]:
    """``wooden`` and ``wooden_easy`` behind ``convex`` from start to goal."""
    new = Setup(controller="cmpc", planner="convex", label="cmpc + corridor")
    old = Setup(controller="cmpc", planner="convex", follow=BEFORE, label="cmpc before")
    res = compare([new], layouts=["wooden", "wooden_easy"], seeds=range(episodes))
    if before > 0:
        res.update(compare([old], layouts=["wooden", "wooden_easy"], seeds=range(before)))
    print(f"\nwooden and wooden_easy behind convex, start to goal: {episodes} episodes each "
          f"(cmpc before: {before})")
    checks = []
    for board in ("wooden", "wooden_easy"):
        rows = {name: r.where(layout=board).summary for name, r in res.items()}
        print(table(rows, title=f"board {board}"))
        s = rows["cmpc + corridor"]
        checks.append(Target(f"{board} + convex: 0 falls in {episodes}", s["falls"] == 0,
                             f"{s['falls']} (cmpc before: "
                             f"{rows['cmpc before']['falls'] if 'cmpc before' in rows else '-'})"))
    return res, checks


def trajectory_section(boards) -> list[Target]:
    """The racing line's formulations and solvers on the hard tuning boards' courses: the line's
    QP by Clarabel and OSQP and the minimum-time NLP by IPOPT over the whole course (CPU s and
    the line's time at its speeds); re-optimisation over 0.3 m from a displaced ball by
    Clarabel, OSQP and DAQP (dense; a whole course is too large for it)."""
    import gymnasium as gym
    import numpy as np

    import maze as _maze  # noqa: F401
    from controllers import make_controller
    from experiments.evaluation import build_graph
    from planners.corridor import corridor_of
    from planners.profile import max_accel_for_tilt, speed_profile
    from planners.trajectory import Limits, TrajectoryError, min_time_nlp, racing_line

    print(f"\nthe racing line on the hard tuning boards' courses ({load()}; CPU seconds, the "
          f"follower's limits: 80 % of the tilt's acceleration per axis, the tilt-rate jerk)")
    rows, cpu_line, reopt = [], [], {"clarabel": [], "osqp": [], "daqp": []}
    for m in boards:
        env = gym.make("Labyrinth-v0", maze=m)
        low = make_controller("cmpc", env=env)
        env.close()
        g = build_graph("course", m, low.radius)
        path = g.plan(m.course[0], m.course[-1])
        a = 0.8 * max_accel_for_tilt(low.u_max)  # the follower's line_accel_share and jerk_share
        lim = Limits(accel=a, max_speed=0.5, jerk=lambda xy, low=low: low.jerk_at(xy))
        c0 = time.process_time()
        cor = corridor_of(g, path)
        t_cor = time.process_time() - c0
        prof = speed_profile(path, 0.6 * max_accel_for_tilt(low.u_max), 0.5, cspace=g.cspace,
                             lag=low.lag_at(path))
        row = {"board": m.name, "length": float(cor.arc[-1]), "taut": prof.duration(),
               "corridor": t_cor, "regions": len(cor)}
        line = None
        for solver, it in (("clarabel", 200), ("osqp", 20000)):
            c0 = time.process_time()
            try:
                tr = racing_line(cor, lim, solver=solver, max_iter=it,
                                 tracking_error=low.tracking_error)
                row[solver] = (time.process_time() - c0, tr.duration)
                if solver == "clarabel":
                    line = tr
                    cpu_line.append(time.process_time() - c0 + t_cor)
            except TrajectoryError as exc:
                row[solver] = (time.process_time() - c0, None)
                print(f"  {m.name} {solver}: {exc}")
        try:
            c0 = time.process_time()
            row["ipopt"] = (time.process_time() - c0, min_time_nlp(line, lim).duration)
            row["ipopt"] = (time.process_time() - c0, row["ipopt"][1])
        except (ImportError, TrajectoryError) as exc:
            row["ipopt"] = None
            print(f"  {m.name} ipopt: {exc}")
        rng = np.random.default_rng(0)
        for _ in range(4):
            k = int(rng.integers(5, len(line.points) - 80))
            p = line.points[k] + rng.normal(0.0, 3e-4, 2)
            for solver in reopt:
                c0 = time.process_time()
                try:
                    line.reoptimize(p, float(line.v[k]), solver=solver,
                                    max_iter=20000 if solver == "osqp" else 200)
                    reopt[solver].append(time.process_time() - c0)
                except TrajectoryError:
                    pass
        rows.append(row)

    def cell(v):
        return "-" if v is None or v[1] is None else f"{v[0]:.2f} / {v[1]:.1f}"

    print(f"  {'board':<24} {'m':>5} {'regions':>7} {'corridor s':>10} {'taut plan s':>11} "
          f"{'clarabel':>13} {'osqp':>13} {'ipopt (NLP)':>13}")
    for r in rows:
        print(f"  {r['board']:<24} {r['length']:5.2f} {r['regions']:7d} {r['corridor']:10.2f} "
              f"{r['taut']:11.1f} {cell(r['clarabel']):>13} {cell(r['osqp']):>13} "
              f"{cell(r['ipopt']):>13}")
    print("  (solver cells: CPU s to make the line / the line's time at its speeds, s; taut "
          "plan: the plan's own speed profile, the follower before corridors)")
    for solver, v in reopt.items():
        if v:
            print(f"  re-optimisation over 0.3 m by {solver}: median {np.median(v) * 1e3:.1f} ms,"
                  f" max {max(v) * 1e3:.1f} ms CPU ({len(v)} solves)")
    v = reopt["clarabel"]
    return [Target("racing line of a whole ~2 m course <= 2 s CPU (corridor + line)",
                   bool(cpu_line) and max(cpu_line) <= 2.0,
                   f"max {max(cpu_line):.2f} s over {len(cpu_line)} boards" if cpu_line else "-"),
            Target("re-optimisation from the ball <= 50 ms CPU", bool(v) and max(v) <= 0.05,
                   f"median {np.median(v) * 1e3:.1f} ms, max {max(v) * 1e3:.1f} ms over "
                   f"{len(v)}" if v else "-")]


def tracking_section(low) -> None:
    """The low level's cross-track error per speed (what the line keeps as extra room)."""
    stats_ = low.tracking_stats()
    print("\ncmpc's cross-track error per speed bin (the racing line keeps the p99 as extra "
          "room from holes on the outer side of its turns; controllers.cmpc.TRACKING_P99):")
    print(f"  {'speed up to m/s':>16} {'steps':>7} {'p50 mm':>7} {'p99 mm':>7} {'table mm':>8}")
    for b in stats_:
        ref = float(low.tracking_error(min(b["upto"], 0.5) - 1e-6))
        print(f"  {b['upto']:>16.2f} {b['n']:>7d} {b['p50_m'] * 1e3:>7.2f} "
              f"{b['p99_m'] * 1e3:>7.2f} {ref * 1e3:>8.2f}")


def main(argv: list[str] | None = None) -> int:
    from controllers import available
    from maze import suite

    parser = argparse.ArgumentParser(prog="python -m experiments.bench control")
    parser.add_argument("--families", default=",".join(suite.families()),
                        help="suite families (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="the suite's quick subset")
    parser.add_argument("--controllers", default=",".join(BASELINES),
                        help="comma-separated controllers (default: %(default)s)")
    parser.add_argument("--planner", default="convex")
    parser.add_argument("--seeds", type=int, default=5, help="run seeds (default: %(default)s)")
    parser.add_argument("--course-boards", default="wooden",
                        help="boards with a course for the course runs (default: %(default)s)")
    parser.add_argument("--course-episodes", type=int, default=20,
                        help="episodes per course board (0: skip)")
    parser.add_argument("--quiet", action="store_true", help="no per-layout progress lines")
    parser.add_argument("--before", action="store_true",
                        help="the suite also for 'cmpc before' (no corridor, no racing line)")
    parser.add_argument("--no-suite", action="store_true", help="skip the suite")
    parser.add_argument("--hard-episodes", type=int, default=10,
                        help="hard boards: episodes per board and mode (0: skip)")
    parser.add_argument("--before-episodes", type=int, default=10,
                        help="hard and wooden boards: episodes of 'cmpc before' (0: none)")
    parser.add_argument("--wooden-episodes", type=int, default=20,
                        help="wooden / wooden_easy behind convex: episodes each (0: skip)")
    parser.add_argument("--checkpoint", default=None,
                        help="the ddpg controller's policy file (default: its shipped one)")
    parser.add_argument("--trajectory", action="store_true",
                        help="the racing line's formulations and solvers, and the tracking error")
    args = parser.parse_args(argv)
    chosen = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    unknown = [c for c in chosen if c not in available()]
    if unknown or not chosen:
        parser.error(f"unknown controller(s) {unknown}; known: {', '.join(available())}")
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    t_start, c_start = time.perf_counter(), time.process_time()
    if args.no_suite:
        print(f"control benchmark ({load()}): suite v{suite.VERSION} skipped (--no-suite)")
    else:
        print(f"control benchmark ({load()}): suite v{suite.VERSION}, families "
              f"{', '.join(families)}{' (quick)' if args.quick else ''}, start to goal, "
              f"{args.seeds} seed(s), the env's default time limits, planner {args.planner}")
    if args.checkpoint is not None and not Path(args.checkpoint).is_file():
        parser.error(f"--checkpoint {args.checkpoint}: no such file")
    setups = _setups(chosen, args.planner, args.checkpoint)
    if args.before and "cmpc" in chosen:
        setups.append(Setup(controller="cmpc", planner=args.planner, follow=BEFORE,
                            label="cmpc before"))
    results = {} if args.no_suite else compare(
        setups, layouts=families, quick=args.quick, seeds=range(args.seeds),
        progress=None if args.quiet else print)
    print()
    checks: list[Target] = []
    if results:
        print_suite(results, families, args.seeds)
        checks = suite_targets(results, args.planner)
        checks += corridor_suite_targets(results, args.planner, families)
    cm = results.get(f"cmpc + {args.planner}")
    if cm is not None and cm.controllers.get("low") is not None:
        st = cm.controllers["low"].solve_time_stats
        print(f"cmpc time per step: CPU median {st['cpu_median_s'] * 1e3:.2f} ms, p99 "
              f"{st['cpu_p99_s'] * 1e3:.2f} ms; wall median {st['median_s'] * 1e3:.2f} ms, p99 "
              f"{st['p99_s'] * 1e3:.2f} ms; {st['solves']} solves, {st['fallbacks']} fallbacks")
    if args.course_episodes > 0 and args.course_boards:
        boards = [b.strip() for b in args.course_boards.split(",") if b.strip()]
        _, course_checks = course_runs(chosen, boards, args.course_episodes, args.checkpoint)
        checks += course_checks
    progress = None if args.quiet else print
    hard = {}
    if args.hard_episodes > 0:
        hard, more = hard_runs(args.hard_episodes, args.before_episodes, progress)
        checks += more
    if args.wooden_episodes > 0:
        _, more = wooden_runs(args.wooden_episodes, args.before_episodes)
        checks += more
    if args.trajectory:
        from experiments.evaluation import resolve_layouts

        checks += trajectory_section(resolve_layouts("hard", holdout=False))
        low = hard.get("course", {}).get("cmpc + corridor")
        if low is not None and low.controllers.get("low") is not None:
            tracking_section(low.controllers["low"])
    for res in hard.values():
        low = res.get("cmpc + corridor")
        if low is not None and low.controllers.get("low") is not None:
            st = low.controllers["low"].solve_time_stats
            checks.append(Target("cmpc with corridor rows (hard boards): p99 CPU per step < 5 ms",
                                 st["cpu_p99_s"] < 0.005,
                                 f"{st['cpu_p99_s'] * 1e3:.2f} ms (median "
                                 f"{st['cpu_median_s'] * 1e3:.2f}); {st['solves']} solves, "
                                 f"{st['fallbacks']} fallbacks, {st['holds']} held, "
                                 f"{st['soft_solves']} with soft rows ({st['soft_rows']} rows)"))
    print()
    report(checks)
    every = summarize([r for res in results.values() for r in res.records])
    print(f"total {every['episodes']} suite episodes in {time.perf_counter() - t_start:.0f} s "
          f"wall, {time.process_time() - c_start:.0f} s CPU ({load()})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
