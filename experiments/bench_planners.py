"""Planner benchmark: ``python -m experiments.bench planners [--pairs N] [--quick]
[--families F,...] [--no-scaling] [--planners P,...]``.

1. Scaling: ``convex``, ``attraction`` and ``astar`` on ``generate("backtracker", n, n, seed=0)``
   for n = 25, 50, 100, 150, 300 cells (2 cm): build time (C-space included) as the best of
   several builds, in CPU seconds of this process (what another job on a shared machine does
   not inflate) and in wall seconds, peak memory (tracemalloc, a build of its own), and the
   growth exponents fitted to time against the side. The machine's load is printed.
2. The generalisation suite, per family (``maze.suite``): every planner's nodes, build time,
   pair success, exact validity of every path, median path ratio against the exact-ish
   shortest path (:class:`planners.evaluate.Reference`) after shortcutting, coverage; then the
   targets of ``convex`` and ``attraction``, each PASS or MISS. Nothing here is tuned on these
   layouts. Planners that cannot run on a layout in the time of the benchmark are skipped
   with the reason printed. ``--families`` runs some families only and ``--no-scaling`` skips
   part 1, so that families can run in parallel processes; ``--planners`` leaves the others out
   of the tables.
"""

from __future__ import annotations

import argparse
import math
import os
import time
import tracemalloc

import numpy as np

import planners
from maze import Maze, generate
from maze.geometry import STEEL_BALL_RADIUS
from planners.evaluate import Reference, sample_pairs

SIDES = (25, 50, 100, 150, 300)
# Free pixels above which a planner is skipped on a suite layout (the reason is printed):
# floodfill and los grow regions ring by ring in Python; curiosity's fixations each flood a
# fovea of the fine raster (minutes on a real board); astar's 100 queries each search every
# free pixel.
SKIP_ABOVE = {"floodfill": 400_000, "los": 400_000, "curiosity": 150_000, "astar": 250_000}
PRM_CAP = 12_800  # largest prm tried when finding the samples that join every pair
BOARD_MS = 100.0  # target: convex and attraction build on a real board in this many ms
BIG_S, BIG_MB = 3.0, 1000.0  # target on the 300 x 300-cell maze


def board_clearance(m: Maze) -> float:
    """The wall clearance a run plans with on ``m`` (:meth:`maze.Maze.clearances`)."""
    return m.clearances(STEEL_BALL_RADIUS)[0]


def load() -> str:
    """The machine's load averages (1, 5, 15 min) over its cores, for the record."""
    try:
        one, five, fifteen = os.getloadavg()
    except OSError:
        return "load unknown"
    return f"load {one:.1f} / {five:.1f} / {fifteen:.1f} on {os.cpu_count()} cores"


def timed_build(name: str, m: Maze, repeats: int, **kw) -> tuple[object, float, float]:
    """Build ``repeats`` times; returns the last graph and the best CPU and wall seconds (the
    C-space included)."""
    cpu, wall, g = math.inf, math.inf, None
    for _ in range(repeats):
        del g
        c0, w0 = time.process_time(), time.perf_counter()
        g = planners.build(name, m, seed=0, **kw)
        cpu = min(cpu, time.process_time() - c0)
        wall = min(wall, time.perf_counter() - w0)
    return g, cpu, wall


def repeats_for(seconds: float) -> int:
    """Builds to take the best of: more for short builds, whose times scatter most."""
    return 7 if seconds < 0.2 else 5 if seconds < 1.0 else 3 if seconds < 5.0 else 1


def peak_mb(name: str, m: Maze) -> float:
    """Peak memory of one build (tracemalloc), MB."""
    tracemalloc.start()
    planners.build(name, m, seed=0)
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return peak


def scaling(sides=SIDES) -> list[tuple[str, bool, str]]:
    """Build time and peak memory against the side; returns the PASS/MISS lines."""
    names = ("convex", "attraction", "astar")
    rows = {n: [] for n in names}
    print(f"\nscaling on generate('backtracker', n, n, seed=0), 2 cm cells ({load()}): best "
          f"build CPU s / wall s / peak MB")
    print(f"{'side':>6}" + "".join(f"{n:>30}" for n in names))
    for side in sides:
        m = generate("backtracker", side, side, seed=0)
        line = f"{side:>6}"
        for n in names:
            g, cpu, wall = timed_build(n, m, 1)
            g, cpu2, wall2 = timed_build(n, m, repeats_for(wall) - 1) if repeats_for(wall) > 1 \
                else (g, cpu, wall)
            cpu, wall = min(cpu, cpu2), min(wall, wall2)
            del g
            peak = peak_mb(n, m)
            rows[n].append((side, cpu, wall, peak))
            line += f"{cpu:>10.3f} {wall:>8.3f} s {peak:>6.0f} MB"
        print(line, flush=True)
    lines = []
    for n in names:
        s, c, w = np.array([(r[0], r[1], r[2]) for r in rows[n]]).T
        kc = np.polyfit(np.log(s), np.log(c), 1)[0] if len(s) > 1 else float("nan")
        kw = np.polyfit(np.log(s), np.log(w), 1)[0] if len(s) > 1 else float("nan")
        print(f"  {n}: build time grows as side^{kc:.2f} (CPU), side^{kw:.2f} (wall)")
    astar300 = next((x for x in rows["astar"] if x[0] == 300), None)
    for n in ("convex", "attraction"):
        r = next((r for r in rows[n] if r[0] == 300), None)
        if r is None:
            continue
        lines.append((f"{n} on 300 x 300 cells <= {BIG_S:g} s and <= {BIG_MB:g} MB",
                      r[1] <= BIG_S and r[3] <= BIG_MB,
                      f"{r[1]:.2f} s CPU ({r[2]:.2f} s wall), {r[3]:.0f} MB peak; astar "
                      f"{astar300[1]:.2f} s CPU" if astar300 else ""))
    print(f"  ({load()})")
    return lines


def prm_needed(m: Maze, cs, n_pairs: int, cap: int = PRM_CAP) -> int | None:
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
    ap.add_argument("--out", default="outputs/bench", help="(unused; kept for old scripts)")
    ap.add_argument("--families", default=None, help="comma-separated suite families "
                    "(default: all)")
    ap.add_argument("--no-scaling", action="store_true", help="skip the scaling runs")
    ap.add_argument("--planners", default=None, help="comma-separated planners for the suite "
                    "tables (default: all; convex and attraction are always run)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    print(f"planner benchmark ({load()})")
    targets: list[tuple[str, bool, str]] = []
    if not args.no_scaling:
        targets += scaling(SIDES[:3] + (300,) if args.quick else SIDES)
    names = planners.available()
    if args.planners:
        chosen = {p.strip() for p in args.planners.split(",") if p.strip()}
        unknown = sorted(chosen - set(names))
        if unknown:
            ap.error(f"unknown planners {unknown}; known: {names}")
        names = [n for n in names if n in chosen | {"convex", "attraction"}]
    from maze import suite

    families = suite.families()
    if args.families:
        chosen = [f.strip() for f in args.families.split(",") if f.strip()]
        unknown = sorted(set(chosen) - set(families))
        if unknown:
            ap.error(f"unknown families {unknown}; the suite has {families}")
        families = chosen
    for family in families:
        mazes = suite.layouts(family, quick=args.quick)
        t_fam = time.perf_counter()
        print(f"\nfamily {family}: {len(mazes)} layouts, {args.pairs} pairs each; medians over "
              f"layouts (worst in brackets); build in CPU ms ({load()})", flush=True)
        rows: dict[str, list[dict]] = {n: [] for n in names}
        skipped: dict[str, list[str]] = {n: [] for n in names}
        needed = {}
        for m in mazes:
            cs = planners.CSpace(m, board_clearance(m))
            ref = Reference(cs)
            free = int(cs.free_px.sum())
            for n in names:
                if n == "course" and m.course is None:
                    skipped[n].append("no course")
                    continue
                if free > SKIP_ABOVE.get(n, math.inf):
                    skipped[n].append(f"{free} free pixels > {SKIP_ABOVE[n]}")
                    continue
                reps = 5 if family == "boards" and n in ("convex", "attraction") else 1
                g, cpu, wall = timed_build(n, m, reps, clearance=board_clearance(m))
                r = planners.evaluate(g, m, n_pairs=args.pairs, seed=1, reference=ref)
                r["build_s"], r["build_wall_s"] = cpu, wall
                rows[n].append(r)
                del g
            needed[m.name] = prm_needed(m, cs, args.pairs)
        head = (f"{'planner':<11}{'nodes':>8}{'build ms':>10}{'success':>14}{'valid':>8}"
                f"{'ratio sc':>15}{'coverage':>10}")
        print(head + "\n" + "-" * len(head))
        for n in names:
            rs = rows[n]
            why = sorted(set(skipped[n]))
            note = (f"  [skipped on {len(skipped[n])}/{len(mazes)}: {'; '.join(why[:2])}"
                    + (" ..." if len(why) > 2 else "") + "]") if skipped[n] else ""
            if not rs:
                print(f"{n:<11}{'(skipped)':>10}{note}")
                continue

            def col(k, rs=rs):
                return np.array([r[k] for r in rs], dtype=float)

            print(f"{n:<11}{np.median(col('nodes')):>8.0f}{np.median(col('build_s')) * 1e3:>10.0f}"
                  f"{np.median(col('pair_success')):>7.2f} ({col('pair_success').min():.2f})"
                  f"{col('path_valid').min():>8.2f}"
                  f"{np.nanmedian(col('path_ratio_shortcut_median')):>8.3f} "
                  f"({_fmt(np.nanmax(col('path_ratio_shortcut_median')), '.2f')})"
                  f"{np.median(col('coverage')):>10.2f}{note}")
        got = [v for v in needed.values() if v]
        print(f"prm joins every pair with {min(got) if got else '-'}-{max(got) if got else '-'} "
              f"samples ({sum(v is None for v in needed.values())} layouts need more than "
              f"{PRM_CAP}); family in {time.perf_counter() - t_fam:.0f} s", flush=True)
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
            # where prm needs more than PRM_CAP samples, nodes / PRM_CAP bounds the ratio
            fr = [r["nodes"] / (needed[r["maze"]] or PRM_CAP) for r in rs]
            over = sum(1 for r in rs if not needed[r["maze"]])
            targets.append((f"{family}: {n} nodes <= 1/4 of prm's for the same pairs",
                            max(fr) <= 0.25, f"worst {max(fr):.3f} of prm's"
                            + (f" (on {over} layouts prm needs more than {PRM_CAP} samples: "
                               f"a bound)" if over else "")))
            if family == "boards":
                ms = max(r["build_s"] for r in rs) * 1e3
                wall = max(r["build_wall_s"] for r in rs) * 1e3
                targets.append((f"boards: {n} builds in <= {BOARD_MS:g} ms", ms <= BOARD_MS,
                                f"worst {ms:.0f} ms CPU, best of 5 ({wall:.0f} ms wall)"))
    print(f"\ntargets ({load()})")
    for text, ok, detail in targets:
        print(f"  {'PASS' if ok else 'MISS'}  {text}: {detail}")
    print(f"{sum(ok for _, ok, _ in targets)}/{len(targets)} targets met in "
          f"{time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
