"""Benchmark of the low level: ``python -m experiments.bench control [--generated N]
[--controllers a,b,...]``.

On ``classic``, ``rooms``, ``spiral`` and ``N`` seeded generated layouts (default 20), one episode
each from the layout's start to its goal:

- every controller behind the ``convex`` planner (success, median time to goal, wall hits, median
  arrival speed);
- the best controller (``mpc``) with no planner, straight at the goal (the flat baseline);

and checks the targets: the planned best controller succeeds in at least 90 % of the layouts with
no falls, and ``mpc`` beats ``pid`` on median time to goal and on wall hits (ratios measured in
this run). ``--controllers`` picks the controllers (e.g. ``ddpg`` for the learnt policy, or
``mpc,ddpg``); the 90 % and no-falls targets then apply to ``mpc`` and to every controller
outside the default four, and the ``mpc`` / ``pid`` comparison and the flat baseline run only
when those controllers are in the list.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

BEST = "mpc"
CONTROLLERS = ("direction", "knn", "pid", "mpc")
KINDS = ("backtracker", "braid", "rooms")


def layouts(n_generated: int) -> list:
    """The built-in ``classic``, ``rooms``, ``spiral`` and ``n_generated`` seeded layouts."""
    from maze import Maze, generate

    out = [Maze.named(n) for n in ("classic", "rooms", "spiral")]
    for i in range(n_generated):
        size = 13 + 2 * (i % 3)
        out.append(generate(KINDS[i % len(KINDS)], size, size, seed=i))
    return out


def _row(name: str, eps: list[dict]) -> dict:
    ok = [e for e in eps if e["success"]]

    def med(key):
        vals = [e[key] for e in ok if e[key] is not None]
        return float(np.median(vals)) if vals else None

    return {"setup": name, "n": len(eps), "success": float(np.mean([e["success"] for e in eps])),
            "time": med("time_to_goal_s"), "hits": int(sum(e["wall_hits"] for e in eps)),
            "falls": int(sum(e["falls"] for e in eps)), "arrival": med("arrival_speed_mps"),
            "replans": int(sum(e["replans"] for e in eps)), "wall_s": 0.0}


def main(argv: list[str] | None = None) -> int:
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    import planners
    from controllers import Physics, PlanFollower, make_controller
    from experiments.run import run_episode

    parser = argparse.ArgumentParser(prog="python -m experiments.bench control")
    parser.add_argument("--generated", type=int, default=20, help="generated layouts")
    parser.add_argument("--max-steps", type=int, default=3000, help="episode limit, steps")
    parser.add_argument("--planner", default="convex")
    parser.add_argument("--controllers", default=",".join(CONTROLLERS),
                        help="comma-separated controller names (default: %(default)s)")
    args = parser.parse_args(argv)
    from controllers import available

    chosen = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    unknown = [c for c in chosen if c not in available()]
    if unknown or not chosen:
        parser.error(f"unknown controller(s) {unknown}; known: {', '.join(available())}")

    mazes = layouts(args.generated)
    setups = [(c, args.planner) for c in chosen] + ([(BEST, None)] if BEST in chosen else [])
    results: dict[tuple, list[dict]] = {s: [] for s in setups}
    wall = dict.fromkeys(setups, 0.0)
    controllers: dict[str, object] = {}
    t_start = time.perf_counter()
    for m in mazes:
        env = gym.make("Labyrinth-v0", maze=m, max_steps=args.max_steps)
        physics = Physics.of_env(env)
        for name in chosen:
            if name not in controllers:  # one physics for all layouts: learn once
                controllers[name] = make_controller(name, physics=physics)
        clearance = physics.radius + 0.001
        graph = planners.build(args.planner, m, clearance=clearance, seed=0)
        for setup in setups:
            name, planner = setup
            follower = PlanFollower(maze=m, planner=graph if planner else None,
                                    low=controllers[name], clearance=clearance)
            t0 = time.perf_counter()
            rec, _ = run_episode(env, follower, None, seed=0)
            wall[setup] += time.perf_counter() - t0
            rec["layout"] = m.name
            results[setup].append(rec)
        env.close()

    rows = []
    for setup in setups:
        name, planner = setup
        row = _row(f"{name} + {planner or 'no planner'}", results[setup])
        row["wall_s"] = wall[setup]
        rows.append(row)

    def f(v, fmt):
        return format(v, fmt) if v is not None else "-"

    print(f"control benchmark: {len(mazes)} layouts (classic, rooms, spiral, {args.generated} "
          f"generated), one episode each, limit {args.max_steps * 0.01:g} s simulated")
    head = (f"{'setup':<22} {'success':>8} {'median_t_s':>10} {'hits':>5} {'falls':>5} "
            f"{'replans':>7} {'arrival_mps':>11} {'wall_s':>7}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['setup']:<22} {r['success']:8.0%} {f(r['time'], '10.2f')} {r['hits']:5d} "
              f"{r['falls']:5d} {r['replans']:7d} {f(r['arrival'], '11.3f')} {r['wall_s']:7.1f}")
    failed = [f"{r['setup']}: {e['layout']} ({e['reason']})" for r, s in zip(rows, setups,
              strict=True) for e in results[s] if not e["success"] and s[1]]
    if failed:
        print("failures: " + "; ".join(failed))

    targets = [c for c in chosen if c == BEST or (c not in CONTROLLERS)] or [chosen[0]]
    checks = []
    for name in targets:
        row = rows[chosen.index(name)]
        checks += [
            (f"{name} + {args.planner}: success >= 90 %", row["success"] >= 0.9,
             f"{row['success']:.0%}"),
            (f"{name} + {args.planner}: no falls", row["falls"] == 0, f"{row['falls']} falls"),
        ]
    if BEST in chosen and "pid" in chosen:
        best, pid = rows[chosen.index(BEST)], rows[chosen.index("pid")]
        if best["time"] is not None and pid["time"] is not None:
            ratio = best["time"] / pid["time"]
            checks.append((f"{BEST} faster than pid (median time ratio < 1)", ratio < 1.0,
                           f"{ratio:.2f} ({best['time']:.2f} s / {pid['time']:.2f} s)"))
        else:
            checks.append((f"{BEST} faster than pid", False, "no successful episodes to compare"))
        checks.append((f"{BEST} fewer wall hits than pid", best["hits"] < pid["hits"],
                       f"{best['hits']} vs {pid['hits']}"))
    print()
    for label, ok, detail in checks:
        print(f"{'PASS' if ok else 'MISS'}  {label}: {detail}")
    if BEST in chosen:
        print(f"info  {BEST} without a planner (flat baseline): success {rows[-1]['success']:.0%}")
    print(f"total {time.perf_counter() - t_start:.0f} s")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    raise SystemExit(main())
