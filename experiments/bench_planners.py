"""Planner benchmark: ``python -m experiments.bench planners [--pairs N] [--out DIR]``.

Every planner on the built-in layouts and 20 generated ones (backtracker, braid and rooms of
11-25 cells): graph size, build time (C-space included; best of three builds for planners under
0.25 s; absolute and as a ratio to the astar baseline built in the same run), pair success,
path ratios against the any-angle optimum, coverage, edge validity and foveal steps; then the
targets, each PASS or MISS. Also draws every planner on ``classic`` side by side.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import planners
from maze import Maze, generate
from maze.render import draw_graph, new_figure, save_figure
from planners.cspace import CSpace
from planners.evaluate import Reference, sample_pairs

SIZES = (11, 13, 15, 17, 19, 21, 23, 25)
KINDS = ("backtracker", "braid", "rooms")


def layouts(n_generated: int = 20) -> list[Maze]:
    """The built-in layouts, then ``n_generated`` procedural ones (seeds 0, 1, ...)."""
    out = [Maze.named(n) for n in Maze.names()]
    for i in range(n_generated):
        size = SIZES[i % len(SIZES)] if i < n_generated - 2 else 25  # two extra 25x25 ones
        out.append(generate(KINDS[i % len(KINDS)], size, size, seed=i))
    return out


def joins_all(graph, starts: np.ndarray, goals: np.ndarray) -> bool:
    """Whether ``graph.plan`` joins every pair (stops at the first failure)."""
    for s, g in zip(starts, goals, strict=True):
        try:
            graph.plan(s, g)
        except planners.NoPath:
            return False
    return True


def prm_needed(maze: Maze, n_pairs: int, cap: int = 25_600) -> int | None:
    """Smallest sample count (doubling from 50) at which prm joins every evaluation pair (the
    pairs ``evaluate`` draws with seed 1); None if more than ``cap``."""
    starts, goals = sample_pairs(CSpace(maze), n_pairs, np.random.default_rng(1))
    n = 50
    while n <= cap:
        if joins_all(planners.build("prm", maze, seed=0, samples=n), starts, goals):
            return n
        n *= 2
    return None


def _fmt(v, spec=".2f"):
    return "-" if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench planners")
    ap.add_argument("--pairs", type=int, default=100, help="start/goal pairs per layout")
    ap.add_argument("--generated", type=int, default=20, help="procedural layouts")
    ap.add_argument("--out", default="outputs/bench", help="folder of the picture")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    names = planners.available()
    rows: dict[str, list[dict]] = {n: [] for n in names}
    needed: dict[str, int | None] = {}
    mazes = layouts(args.generated)
    for m in mazes:
        ref = Reference(CSpace(m))
        for n in names:
            g = planners.build(n, m, seed=0)
            r = planners.evaluate(g, m, n_pairs=args.pairs, seed=1, reference=ref)
            r["size"] = m.shape
            # build time: best of 3 for the quick planners (other processes share the cores)
            if r["build_time_s"] < 0.25:
                r["build_time_s"] = min([r["build_time_s"]] + [
                    planners.build(n, m, seed=0).stats["build_time_s"] for _ in range(2)])
            rows[n].append(r)
        needed[m.name] = prm_needed(m, args.pairs)
    astar_ms = {r["maze"]: r["build_time_s"] * 1e3 for r in rows["astar"]}

    print(f"\n{len(mazes)} layouts ({len(Maze.names())} built-in + {args.generated} generated), "
          f"{args.pairs} pairs each; means over layouts (worst in brackets)\n")
    head = (f"{'planner':<11}{'nodes':>8}{'edges':>8}{'build ms':>10}{'x astar':>9}"
            f"{'success':>14}{'ratio':>14}{'shortcut':>14}{'coverage':>14}{'edges ok':>10}"
            f"{'fov steps':>11}")
    print(head)
    print("-" * len(head))
    for n in names:
        rs = rows[n]
        def get(k, rs=rs):
            return np.array([r[k] for r in rs], dtype=float)

        ms = get("build_time_s") * 1e3
        rel = np.mean([r["build_time_s"] * 1e3 / max(astar_ms[r["maze"]], 1e-6) for r in rs])
        ratio, short = get("path_ratio"), get("path_ratio_shortcut")
        fs = [r["foveal_steps"] for r in rs if "foveal_steps" in r]
        print(f"{n:<11}{get('nodes').mean():>8.0f}{get('edges').mean():>8.0f}{ms.mean():>10.1f}"
              f"{rel:>9.1f}"
              f"{get('pair_success').mean():>8.3f} ({get('pair_success').min():.2f})"
              f"{np.nanmean(ratio):>8.3f} ({np.nanmax(ratio):.2f})"
              f"{np.nanmean(short):>8.3f} ({np.nanmax(short):.2f})"
              f"{get('coverage').mean():>8.3f} ({get('coverage').min():.2f})"
              f"{get('edge_validity').min():>10.3f}{(max(fs) if fs else '-'):>11}")

    print("\nper layout: nodes of convex / attraction / prm needed for 100 % pair success; "
          "build ms (x astar) on 25x25")
    for i, m in enumerate(mazes):
        c, a = rows["convex"][i], rows["attraction"][i]
        big = m.shape == (25, 25)
        c_ms, a_ms = c["build_time_s"] * 1e3, a["build_time_s"] * 1e3
        extra = (f"  build convex {c_ms:.1f} ms ({c_ms / astar_ms[m.name]:.0f}x astar)"
                 f"  attraction {a_ms:.1f} ms ({a_ms / astar_ms[m.name]:.0f}x)" if big else "")
        cur = rows["curiosity"][i].get("foveal_steps")
        print(f"  {m.name:<24} {c['nodes']:>4} / {a['nodes']:>4} / {_fmt(needed[m.name], 'd'):>5}"
              f"  ratio {c['path_ratio']:.2f}/{a['path_ratio']:.2f}"
              f"  shortcut {c['path_ratio_shortcut']:.2f}/{a['path_ratio_shortcut']:.2f}"
              f"  curiosity steps {cur}{extra}")

    print("\ntargets")
    results = []

    def target(text: str, ok: bool, detail: str) -> None:
        results.append(ok)
        print(f"  {'PASS' if ok else 'MISS'}  {text}: {detail}")

    for n in ("convex", "attraction"):
        rs = rows[n]
        succ = [r["pair_success"] for r in rs]
        target(f"{n} pair success 100 % on every layout", min(succ) == 1.0,
               f"worst {min(succ):.3f}, {sum(s == 1 for s in succ)}/{len(rs)} layouts")
        raw = np.array([r["path_ratio"] for r in rs])
        target(f"{n} path ratio <= 1.25 raw on every layout", np.nanmax(raw) <= 1.25,
               f"mean {np.nanmean(raw):.3f}, worst {np.nanmax(raw):.3f}")
        sc = np.array([r["path_ratio_shortcut"] for r in rs])
        target(f"{n} path ratio <= 1.10 shortcut on every layout", np.nanmax(sc) <= 1.10,
               f"mean {np.nanmean(sc):.3f}, worst {np.nanmax(sc):.3f}")
        fr = [r["nodes"] / needed[r["maze"]] if needed[r["maze"]] else np.nan for r in rs]
        target(f"{n} nodes <= 1/4 of prm's nodes for 100 % success", np.nanmax(fr) <= 0.25,
               f"mean {np.nanmean(fr):.3f}, worst {np.nanmax(fr):.3f} of prm's"
               + (f"; prm never reached 100 % on {sum(np.isnan(fr))} layouts" if np.isnan(fr).any()
                  else ""))
        big = [r for r in rs if r["size"] == (25, 25)]
        ms = [r["build_time_s"] * 1e3 for r in big]
        rel = [r["build_time_s"] * 1e3 / astar_ms[r["maze"]] for r in big]
        target(f"{n} build < 50 ms on 25x25 layouts", max(ms) < 50.0,
               f"worst {max(ms):.1f} ms over {len(big)} layouts, {np.mean(rel):.0f}x astar's build")
    builtin = [r for r in rows["curiosity"] if r["maze"] in Maze.names()]
    steps = {r["maze"]: r["foveal_steps"] for r in builtin}
    target("curiosity < 500 foveal steps on every built-in layout", max(steps.values()) < 500,
           ", ".join(f"{k} {v}" for k, v in steps.items()))

    fig, axes = new_figure(len(names), size=3.6, ncols=5)
    classic = Maze.named("classic")
    s, gxy = classic.cell_to_world(classic.start), classic.cell_to_world(classic.goal)
    for ax, n in zip(axes, names, strict=True):
        g = planners.build(n, classic, seed=0)
        try:
            path = g.plan(s, gxy)
        except planners.NoPath:
            path = None
        draw_graph(ax, g, classic, path=path, title=f"{n}: {len(g.nodes)} nodes")
    pic = save_figure(fig, Path(args.out) / "planners.png")
    print(f"\npicture: {pic}")
    print(f"{sum(results)}/{len(results)} targets met in {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
