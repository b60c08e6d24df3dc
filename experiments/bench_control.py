"""Benchmark of the low level: ``python -m experiments.bench control [--quick] [--families ...]
[--controllers cmpc,mpc,pid] [--seeds 5] [--course-boards wooden] [--course-episodes 20]``.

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
no more than the MPC's).
"""

from __future__ import annotations

import argparse
import time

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

COURSE_COLUMNS = (("episodes", "n", "d"), ("course_finished", "finished", ".0%"),
                  ("falls", "holes", "d"), ("hits_per_m", "hits/m", ".1f"),
                  ("median_time_to_goal_s", "med_t_s", ".2f"), ("median_pace_mps", "pace", ".3f"))


def _setups(controllers, planner: str | None) -> list[Setup]:
    return [Setup(controller=c, planner=planner) for c in controllers]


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


def course_runs(controllers, boards: list[str], episodes: int) -> tuple[dict, list[Target]]:
    """``episodes`` course runs of each controller on each board (start placed by hand); a
    suite family (``hard``) stands for its boards. With ``ddpg`` beside ``cmpc``: the learned
    level's targets on them (>= 90 % finished, 0 falls, median pace >= cmpc's)."""
    from experiments.evaluation import resolve_layouts

    mazes = resolve_layouts(boards)
    boards = [m.name for m in mazes if m.course is not None]
    results = compare(_setups(controllers, "course"), layouts=mazes, seeds=range(episodes),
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
    args = parser.parse_args(argv)
    chosen = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    unknown = [c for c in chosen if c not in available()]
    if unknown or not chosen:
        parser.error(f"unknown controller(s) {unknown}; known: {', '.join(available())}")
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    t_start, c_start = time.perf_counter(), time.process_time()
    print(f"control benchmark ({load()}): suite {suite.VERSION} families "
          f"{', '.join(families)}{' (quick)' if args.quick else ''}, start to goal, {args.seeds} "
          f"seed(s), the env's default time limits, planner {args.planner}")
    results = compare(_setups(chosen, args.planner), layouts=families, quick=args.quick,
                      seeds=range(args.seeds), progress=None if args.quiet else print)
    print()
    print_suite(results, families, args.seeds)
    checks = suite_targets(results, args.planner)
    cm = results.get(f"cmpc + {args.planner}")
    if cm is not None and cm.controllers.get("low") is not None:
        st = cm.controllers["low"].solve_time_stats
        print(f"cmpc time per step: CPU median {st['cpu_median_s'] * 1e3:.2f} ms, p99 "
              f"{st['cpu_p99_s'] * 1e3:.2f} ms; wall median {st['median_s'] * 1e3:.2f} ms, p99 "
              f"{st['p99_s'] * 1e3:.2f} ms; {st['solves']} solves, {st['fallbacks']} fallbacks")
    if args.course_episodes > 0 and args.course_boards:
        boards = [b.strip() for b in args.course_boards.split(",") if b.strip()]
        _, course_checks = course_runs(chosen, boards, args.course_episodes)
        checks += course_checks
    print()
    report(checks)
    every = summarize([r for res in results.values() for r in res.records])
    print(f"total {every['episodes']} suite episodes in {time.perf_counter() - t_start:.0f} s "
          f"wall, {time.process_time() - c_start:.0f} s CPU ({load()})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
