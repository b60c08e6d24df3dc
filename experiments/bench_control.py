"""Benchmark of the low level: ``python -m experiments.bench control [--quick] [--families ...]
[--controllers cmpc,mpc,pid] [--course-episodes 20]``.

On the generalisation suite (:mod:`maze.suite`: boards, cells, mazes, rooms -- never tuned on),
one episode per layout from its start to its goal, with the env's default time limit, for each
controller behind the ``convex`` planner (the same plan for all of them):

- per family and overall: success, falls into holes, wall hits, median time to goal, mean speed
  along the path on episodes whose path is longer than 1 m, median arrival speed;
- the constrained MPC's time per step (CPU of its thread, and wall clock);
- the wooden board's course (``+planner=course``): finished, holes, median finishing time and
  pace against the real-board record (14.48 s on a course of about 1.9 m).

Targets (issue "Finish a real board fast"): cmpc + convex >= 98 % success, 0 falls, fewer wall
hits than mpc, median time <= 0.6 x mpc's on the episodes both finish, mean speed >= 0.2 m/s on
mazes with paths over 1 m; the wooden course >= 95 % finished, 0 holes, a pace at least 30 %
better than the record's; cmpc's p99 time per step < 10 ms. With ``--controllers ddpg`` the
learned low level's targets are checked against the MPC in the same run (>= 95 % success,
0 falls, median arrival <= 2 cm/s, wall hits <= 2 x, median time <= the MPC's).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

RECORD_S, RECORD_M = 14.48, 1.9  # the best learned player on the real board: time, course length
BASELINES = ("cmpc", "mpc", "pid")


def _summary(eps: list[dict]) -> dict:
    ok = [e for e in eps if e["success"]]
    long = [e for e in ok if e["path_length_m"] > 1.0]

    def med(key, sel=ok):
        vals = [e[key] for e in sel if e[key] is not None]
        return float(np.median(vals)) if vals else None

    return {"n": len(eps), "success": float(np.mean([e["success"] for e in eps])) if eps else 0.0,
            "falls": int(sum(e["falls"] for e in eps)),
            "hits": int(sum(e["wall_hits"] for e in eps)),
            "time": med("time_to_goal_s"), "arrival": med("arrival_speed_mps"),
            "speed_long": (float(np.mean([e["path_length_m"] / e["time_to_goal_s"]
                                          for e in long])) if long else None),
            "n_long": len(long)}


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def _table(title: str, rows: dict[str, dict]) -> None:
    print(title)
    head = (f"  {'setup':<16} {'n':>4} {'success':>8} {'falls':>5} {'hits':>5} {'med_t_s':>8} "
            f"{'v>1m_mps':>9} {'arrival':>8}")
    print(head)
    for name, r in rows.items():
        print(f"  {name:<16} {r['n']:4d} {r['success']:8.0%} {r['falls']:5d} {r['hits']:5d} "
              f"{_fmt(r['time'], '8.2f')} {_fmt(r['speed_long'], '9.3f')} "
              f"{_fmt(r['arrival'], '8.3f')}")


def _paired_ratio(a: list[dict], b: list[dict]) -> tuple[float | None, int]:
    """Median time of ``a`` over median time of ``b`` on the episodes both finished."""
    both = [(x["time_to_goal_s"], y["time_to_goal_s"]) for x, y in zip(a, b, strict=True)
            if x["success"] and y["success"]]
    if not both:
        return None, 0
    ta, tb = np.array(both).T
    return float(np.median(ta) / np.median(tb)), len(both)


def run_layouts(mazes: list, chosen: tuple[str, ...], planner: str, progress: bool = True
                ) -> tuple[dict, dict]:
    """One episode per layout and controller behind one plan; returns records per controller and
    the controllers (for their solve-time statistics)."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    import planners
    from controllers import PlanFollower, make_controller
    from experiments.run import run_episode

    records: dict[str, list[dict]] = {c: [] for c in chosen}
    controllers: dict[str, object] = {}
    for i, m in enumerate(mazes):
        env = gym.make("Labyrinth-v0", maze=m)
        base = env.unwrapped
        for name in chosen:
            if name not in controllers:  # the same physics on every layout: learn once
                controllers[name] = make_controller(name, env=env)
            elif hasattr(controllers[name], "set_geometry"):
                controllers[name].set_geometry(m.geometry)
        t0 = time.perf_counter()
        graph = planners.build(planner, m, seed=0) if planner != "none" else None
        build = time.perf_counter() - t0
        options = {"start": base.fit_point(m.start_xy), "goal": base.fit_point(m.goal_xy)}
        for name in chosen:
            follower = PlanFollower(maze=m, planner=graph, low=controllers[name], env=env)
            rec, _ = run_episode(env, follower, options, seed=0)
            rec.update(layout=m.name, family=m.meta.get("family", "?"), build_s=build)
            records[name].append(rec)
        env.close()
        if progress:
            status = " ".join(f"{n}:{'ok' if records[n][-1]['success'] else 'x'}" for n in chosen)
            print(f"  [{i + 1}/{len(mazes)}] {m.name}: {status}", flush=True)
    return records, controllers


def run_course(n: int, chosen: tuple[str, ...], board: str = "wooden") -> dict[str, list[dict]]:
    """``n`` episodes of each controller along the board's own course (start jittered by up to
    1 mm, as a hand places the ball)."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401
    import planners
    from controllers import PlanFollower, make_controller
    from experiments.run import run_episode
    from maze import Maze

    m = Maze.named(board)
    env = gym.make("Labyrinth-v0", maze=m)
    base = env.unwrapped
    graph = planners.build("course", m)
    out: dict[str, list[dict]] = {}
    for name in chosen:
        c = make_controller(name, env=env)
        rng = np.random.default_rng(0)
        out[name] = []
        for ep in range(n):
            start = m.start_xy + rng.uniform(-0.001, 0.001, size=2)
            if not m.fits(start, base.place_clearance, base.place_hole_clearance):
                start = m.start_xy
            follower = PlanFollower(maze=m, planner=graph, low=c, env=env)
            rec, _ = run_episode(env, follower, {"start": start, "goal": m.goal_xy}, seed=ep)
            out[name].append(rec)
    env.close()
    return out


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
    parser.add_argument("--course-episodes", type=int, default=20,
                        help="episodes along the wooden board's course (0: skip)")
    parser.add_argument("--quiet", action="store_true", help="no per-layout progress lines")
    args = parser.parse_args(argv)
    chosen = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    unknown = [c for c in chosen if c not in available()]
    if unknown or not chosen:
        parser.error(f"unknown controller(s) {unknown}; known: {', '.join(available())}")
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    t_start = time.perf_counter()
    mazes = [m for f in families for m in suite.layouts(f, quick=args.quick)]
    print(f"control benchmark: {len(mazes)} suite layouts ({', '.join(families)}"
          f"{', quick' if args.quick else ''}), one episode each from start to goal, the env's "
          f"default time limits, planner {args.planner}")
    records, controllers = run_layouts(mazes, chosen, args.planner, progress=not args.quiet)
    print()
    for fam in families:
        rows = {f"{c} + {args.planner}": _summary([e for e in records[c] if e["family"] == fam])
                for c in chosen}
        _table(f"family {fam}", rows)
    overall = {c: _summary(records[c]) for c in chosen}
    _table("overall", {f"{c} + {args.planner}": r for c, r in overall.items()})
    for c in chosen:
        failed = [f"{e['layout']} ({e['reason']})" for e in records[c] if not e["success"]]
        if failed:
            print(f"  {c} failures: {'; '.join(failed)}")
    checks: list[tuple[str, bool, str]] = []
    if "cmpc" in chosen:
        st = controllers["cmpc"].solve_time_stats
        print(f"cmpc time per step: CPU median {st['cpu_median_s'] * 1e3:.2f} ms, p99 "
              f"{st['cpu_p99_s'] * 1e3:.2f} ms; wall median {st['median_s'] * 1e3:.2f} ms, p99 "
              f"{st['p99_s'] * 1e3:.2f} ms; {st['solves']} solves, {st['fallbacks']} fallbacks")
        r = overall["cmpc"]
        checks += [("cmpc + convex: success >= 98 %", r["success"] >= 0.98, f"{r['success']:.1%}"),
                   ("cmpc + convex: 0 falls", r["falls"] == 0, f"{r['falls']}"),
                   ("cmpc: p99 CPU time per step < 10 ms", st["cpu_p99_s"] < 0.01,
                    f"{st['cpu_p99_s'] * 1e3:.2f} ms")]
        mazes_long = _summary([e for e in records["cmpc"] if e["family"] == "mazes"])
        if mazes_long["speed_long"] is not None:
            checks.append(("cmpc: mean speed >= 0.2 m/s on mazes with paths > 1 m",
                           mazes_long["speed_long"] >= 0.2,
                           f"{mazes_long['speed_long']:.3f} m/s over {mazes_long['n_long']} "
                           f"episodes"))
        if "mpc" in chosen:
            checks.append(("cmpc fewer wall hits than mpc",
                           r["hits"] < overall["mpc"]["hits"],
                           f"{r['hits']} vs {overall['mpc']['hits']}"))
            ratio, n = _paired_ratio(records["cmpc"], records["mpc"])
            checks.append(("cmpc median time <= 0.6 x mpc's (episodes both finish)",
                           ratio is not None and ratio <= 0.6,
                           "-" if ratio is None else f"{ratio:.2f} on {n} episodes"))
    if "ddpg" in chosen:
        mpc = "cmpc" if "cmpc" in chosen else "mpc" if "mpc" in chosen else None
        r = overall["ddpg"]
        checks += [("ddpg + convex: success >= 95 %", r["success"] >= 0.95, f"{r['success']:.1%}"),
                   ("ddpg + convex: 0 falls", r["falls"] == 0, f"{r['falls']}"),
                   ("ddpg: median arrival <= 2 cm/s", r["arrival"] is not None
                    and r["arrival"] <= 0.02, _fmt(r["arrival"], ".3f"))]
        if mpc is not None:
            m_r = overall[mpc]
            checks.append((f"ddpg wall hits <= 2 x {mpc}'s", r["hits"] <= 2 * m_r["hits"],
                           f"{r['hits']} vs {m_r['hits']}"))
            ratio, n = _paired_ratio(records["ddpg"], records[mpc])
            checks.append((f"ddpg median time <= {mpc}'s", ratio is not None and ratio <= 1.0,
                           "-" if ratio is None else f"{ratio:.2f} on {n} episodes"))
    if args.course_episodes > 0:
        course = run_course(args.course_episodes, chosen)
        record_pace = RECORD_M / RECORD_S
        print(f"\nwooden board, its own course (+planner=course), {args.course_episodes} "
              f"episodes each; the real-board record: {RECORD_S} s on ~{RECORD_M} m = "
              f"{record_pace:.3f} m/s")
        print(f"  {'setup':<16} {'finished':>8} {'holes':>5} {'hits':>5} {'med_t_s':>8} "
              f"{'pace_mps':>9} {'vs record':>9}")
        for name, eps in course.items():
            s = _summary(eps)
            length = np.median([e["planned_length_m"] for e in eps if "planned_length_m" in e])
            pace = length / s["time"] if s["time"] else None
            print(f"  {name + ' + course':<16} {s['success']:8.0%} {s['falls']:5d} {s['hits']:5d} "
                  f"{_fmt(s['time'], '8.2f')} {_fmt(pace, '9.3f')} "
                  f"{_fmt(pace / record_pace if pace else None, '9.2f')}")
            if name == "cmpc":
                checks += [("wooden course: >= 95 % finished", s["success"] >= 0.95,
                            f"{s['success']:.0%}"),
                           ("wooden course: 0 holes", s["falls"] == 0, f"{s['falls']}"),
                           ("wooden course: pace >= 1.3 x the record's", pace is not None
                            and pace >= 1.3 * record_pace,
                            "-" if pace is None else f"{pace / record_pace:.2f} x "
                            f"({s['time']:.2f} s on {length:.2f} m)")]
    print()
    for label, ok, detail in checks:
        print(f"{'PASS' if ok else 'MISS'}  {label}: {detail}")
    print(f"total {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
