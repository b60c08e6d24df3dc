"""Planner benchmark: ``python -m experiments.bench planners [--pairs N] [--quick] [--out DIR]``.

1. Scaling: ``convex``, ``attraction`` and ``astar`` on ``generate("backtracker", n, n, seed=0)``
   for n = 25, 50, 100, 150, 300 cells (2 cm): build time (C-space included) and peak memory
   (tracemalloc), and the growth exponent fitted to time against the side.
2. The generalisation suite, per family (``maze.suite`` when present; else built-in layouts,
   ``generate()`` and the practice board of the tests): every planner's nodes, build time, pair
   success, exact validity of every path, median path ratio against the exact-ish shortest path
   (:class:`planners.evaluate.Reference`) after shortcutting, coverage; then the targets of
   ``convex`` and ``attraction``, each PASS or MISS. Nothing here is tuned on these layouts.
"""

from __future__ import annotations

import argparse
import math
import time
import tracemalloc
from pathlib import Path

import numpy as np

import planners
from maze import Maze, generate
from maze.geometry import STEEL_BALL_RADIUS
from planners.evaluate import Reference, sample_pairs

SIDES = (25, 50, 100, 150, 300)
PRACTICE = Path(__file__).resolve().parents[1] / "tests" / "planners" / "data" / "practice.yaml"
PY_GROWER_MAX_PX = 400_000  # floodfill and los grow regions in Python: skipped above this


def board_clearance(m: Maze) -> float | None:
    """A metric board is planned with the wall clearance equal to the ball's radius (its
    passages are barely wider than the ball); grids with the default."""
    return STEEL_BALL_RADIUS if m.is_board else None


def suite_families(quick: bool) -> dict[str, list[Maze]]:
    """The generalisation suite (``maze.suite``), or its stand-in until that lands."""
    try:
        from maze import suite

        return {f: suite.layouts(f, quick=quick) for f in suite.families()}
    except ImportError:
        pass
    boards = []
    for name in ("wooden",):
        if name in Maze.names():
            boards.append(Maze.named(name))
    if not boards:
        boards.append(Maze.from_file(PRACTICE))
    cells = []
    for cell, diam in ((0.001, 1.2), (0.002, 2.0), (0.005, 3.0), (0.01, 2.0), (0.02, 4.0)):
        width = max(1, int(round(diam * 2 * STEEL_BALL_RADIUS / cell)))
        n = (width + 1) * (3 if quick else 5) + 1
        cells.append(generate("backtracker", n, n, seed=7, width=width, cell_size=cell))
    sizes = (15, 25) if quick else (15, 25, 50, 100)
    mazes = [generate(k, n, n, seed=i) for i, n in enumerate(sizes)
             for k in ("backtracker", "braid")]
    rooms = [Maze.named("rooms")] + [generate("rooms", n, n, seed=i) for i, n in
                                     enumerate(sizes[:3])]
    return {"boards": boards, "cells": cells, "mazes": mazes, "rooms": rooms}


def scaling(sides=SIDES) -> list[str]:
    """Build time and peak memory against the side; returns the PASS/MISS lines."""
    names = ("convex", "attraction", "astar")
    rows = {n: [] for n in names}
    print("\nscaling on generate('backtracker', n, n, seed=0), 2 cm cells: build s / peak MB")
    print(f"{'side':>6}" + "".join(f"{n:>22}" for n in names))
    for side in sides:
        m = generate("backtracker", side, side, seed=0)
        line = f"{side:>6}"
        for n in names:
            tracemalloc.start()
            t0 = time.perf_counter()
            g = planners.build(n, m, seed=0)
            dt = time.perf_counter() - t0
            peak = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
            rows[n].append((side, dt, peak, len(g.nodes)))
            line += f"{dt:>10.2f} s {peak:>7.0f} MB"
            del g
        print(line)
    lines = []
    for n in names:
        s, t = np.array([(r[0], r[1]) for r in rows[n]]).T
        k = np.polyfit(np.log(s), np.log(t), 1)[0] if len(s) > 1 else float("nan")
        print(f"  {n}: time grows as side^{k:.2f}")
        if n != "astar" and 300 in s:
            r = next(r for r in rows[n] if r[0] == 300)
            lines.append((f"{n} on 300 x 300 cells <= 3 s and <= 1 GB", r[1] <= 3.0 and
                          r[2] <= 1000, f"{r[1]:.2f} s, {r[2]:.0f} MB peak (astar "
                          f"{next(x for x in rows['astar'] if x[0] == 300)[1]:.2f} s)"))
    return lines


def prm_needed(m: Maze, cs, n_pairs: int, cap: int = 12_800) -> int | None:
    """Smallest prm sample count (doubling from 100) joining every evaluation pair; None if
    more than ``cap``."""
    starts, goals = sample_pairs(cs, n_pairs, np.random.default_rng(1))
    n = 100
    while n <= cap:
        g = planners.build("prm", m, cspace=cs, seed=0, samples=n)
        try:
            for s, q in zip(starts, goals, strict=True):
                g.plan(s, q)
            return n
        except planners.NoPath:
            n *= 2
    return None


def _fmt(v, spec=".2f"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench planners")
    ap.add_argument("--pairs", type=int, default=100, help="start/goal pairs per layout")
    ap.add_argument("--quick", action="store_true", help="the suite's quick layouts, smaller "
                    "scaling sides")
    ap.add_argument("--out", default="outputs/bench", help="folder of the speed picture")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    targets: list[tuple[str, bool, str]] = []
    targets += scaling(SIDES[:3] + (300,) if args.quick else SIDES)
    names = planners.available()
    for family, mazes in suite_families(args.quick).items():
        print(f"\nfamily {family}: {len(mazes)} layouts, {args.pairs} pairs each; medians over "
              f"layouts (worst in brackets)")
        head = (f"{'planner':<11}{'nodes':>8}{'build ms':>10}{'success':>14}{'valid':>8}"
                f"{'ratio sc':>15}{'coverage':>10}")
        print(head + "\n" + "-" * len(head))
        rows: dict[str, list[dict]] = {n: [] for n in names}
        needed = {}
        for m in mazes:
            cs = planners.CSpace(m, board_clearance(m))
            ref = Reference(cs)
            for n in names:
                if n == "course" and m.course is None:
                    continue
                if n in ("floodfill", "los") and cs.free_px.size > PY_GROWER_MAX_PX:
                    continue
                t0 = time.perf_counter()
                g = planners.build(n, m, cspace=cs, seed=0)
                build = time.perf_counter() - t0 + g.stats.get("cspace_time_s", 0.0)
                r = planners.evaluate(g, m, n_pairs=args.pairs, seed=1, reference=ref)
                r["build_s"] = build
                rows[n].append(r)
            needed[m.name] = prm_needed(m, cs, args.pairs)
        for n in names:
            rs = rows[n]
            if not rs:
                print(f"{n:<11}{'(no layout: skipped)':>30}")
                continue

            def col(k, rs=rs):
                return np.array([r[k] for r in rs], dtype=float)

            print(f"{n:<11}{np.median(col('nodes')):>8.0f}{np.median(col('build_s')) * 1e3:>10.0f}"
                  f"{np.median(col('pair_success')):>7.2f} ({col('pair_success').min():.2f})"
                  f"{col('path_valid').min():>8.2f}"
                  f"{np.nanmedian(col('path_ratio_shortcut_median')):>8.3f} "
                  f"({_fmt(np.nanmax(col('path_ratio_shortcut_median')), '.2f')})"
                  f"{np.median(col('coverage')):>10.2f}"
                  + (f"  [{len(rs)}/{len(mazes)} layouts]" if len(rs) < len(mazes) else ""))
        for n in ("convex", "attraction"):
            rs = rows[n]
            succ = min(r["pair_success"] for r in rs)
            targets.append((f"{family}: {n} plans 100 % of pairs on every layout", succ == 1.0,
                            f"worst {succ:.2f}"))
            valid = min(r["path_valid"] for r in rs)
            targets.append((f"{family}: {n} paths all valid (exact engine)", valid == 1.0,
                            f"worst {valid:.2f}, least clearance "
                            f"{min(r['min_clearance_m'] for r in rs) * 1e3:.3f} mm"))
            sc = np.array([r["path_ratio_shortcut_median"] for r in rs])
            targets.append((f"{family}: {n} median path ratio <= 1.10 after shortcutting",
                            bool(np.nanmax(sc) <= 1.10), f"worst {np.nanmax(sc):.3f}"))
            fr = [r["nodes"] / needed[r["maze"]] for r in rs if needed[r["maze"]]]
            miss = sum(1 for r in rs if not needed[r["maze"]])
            targets.append((f"{family}: {n} nodes <= 1/4 of prm's for the same pairs",
                            bool(fr) and max(fr) <= 0.25 if fr else miss == len(rs),
                            (f"worst {max(fr):.3f} of prm's" if fr else "")
                            + (f"; prm never joined every pair on {miss} layouts" if miss
                               else "")))
            if family == "boards":
                ms = max(r["build_s"] for r in rs) * 1e3
                targets.append((f"boards: {n} builds in <= 100 ms", ms <= 100.0,
                                f"worst {ms:.0f} ms"))
    print("\ntargets")
    for text, ok, detail in targets:
        print(f"  {'PASS' if ok else 'MISS'}  {text}: {detail}")
    print(f"{sum(ok for _, ok, _ in targets)}/{len(targets)} targets met in "
          f"{time.perf_counter() - t_start:.0f} s")
    del args.out
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
