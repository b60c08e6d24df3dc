"""The results library behind ``python -m experiments.report``: runs of a sweep to tables and plots.

It finds the run folders under some folders (:func:`find_runs`), reads each into a row of
``results.csv`` and rows of ``episodes.csv`` (:func:`read_run`, :func:`collect`), summarises them
per agent over seeds (:func:`summary_table`, :func:`success_by_layout`, :func:`to_markdown`),
gathers what the charts of :mod:`experiments.charts` show (:func:`plot_bars`,
:func:`plot_success_vs_size`, :func:`plot_trajectory_grid`) and writes the whole report, each
file complete or not at all (:func:`write_report`). The command line is :mod:`experiments.report`.

A run without ``metrics.json`` is failed; its error comes from ``error.txt``
(:class:`experiments.callbacks.RecordFailure`) or the last error line of its log. The path ratio
of an episode is the ball's path length over the shortest collision-free path between its start
and goal (:class:`planners.evaluate.Reference`) less the goal tolerance, over successful
episodes; the plan ratio is the first plan's length over the shortest path.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
from collections.abc import Iterable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from experiments.io import ERROR_FILE, atomic_file, save_figure, write_text

log = logging.getLogger(__name__)

RUN_COLUMNS = [
    "run", "status", "error", "experiment", "overrides", "layout", "layout_shape",
    "layout_cells", "controller", "planner", "sim", "seed", "episodes", "success_rate",
    "median_time_to_goal_s", "median_arrival_speed_mps", "wall_hits_per_episode",
    "replans_per_episode", "falls", "no_plan", "path_ratio", "plan_ratio", "graph_nodes",
    "graph_edges", "build_ms",
]
EPISODE_COLUMNS = [
    "run", "layout", "layout_cells", "controller", "planner", "sim", "seed", "episode",
    "success", "time_to_goal_s", "path_length_m", "planned_length_m", "shortest_m", "path_ratio",
    "plan_ratio", "wall_hits", "replans", "falls", "arrival_speed_mps", "reason",
]
# (column of the summary, heading, format): the columns of the results table.
TABLE = [
    ("success_rate", "success", "pct"),
    ("median_time_to_goal_s", "time to goal (s)", ".2f"),
    ("wall_hits", "wall hits / ep", ".1f"),
    ("replans", "replans / ep", ".2f"),
    ("arrival_speed_mps", "arrival (m/s)", ".3f"),
    ("graph_nodes", "graph nodes", ".0f"),
    ("build_ms", "build (ms)", ".1f"),
    ("path_ratio", "path ratio", ".2f"),
]
NO_PLANNER = "none"


class NoRuns(ValueError):
    """A folder holds no runs of ``experiments.run``."""


# ---------------------------------------------------------------------------- reading runs
def _natural_key(path: Path) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(path))]


def find_runs(roots: Iterable[str | Path]) -> list[Path]:
    """Run folders under ``roots``: those with ``.hydra/overrides.yaml`` or ``metrics.json``.

    Raises:
        NoRuns: a root is missing or holds no run.
    """
    found: set[Path] = set()
    for root in map(Path, roots):
        if not root.is_dir():
            raise NoRuns(f"{root}: no such directory")
        here = {p.parent.parent for p in root.rglob("overrides.yaml") if p.parent.name == ".hydra"}
        here |= {p.parent for p in root.rglob("metrics.json") if p.parent.name != ".hydra"}
        here |= {p.parent for p in root.rglob(ERROR_FILE)}  # a failed run outside Hydra
        here = {d for d in here if _is_run_dir(d)}
        if not here:
            raise NoRuns(f"{root}: no runs found (expected run folders with .hydra/overrides.yaml "
                         "or metrics.json of experiments.run, e.g. the numbered folders of a "
                         "multirun)")
        found |= here
    return sorted(found, key=_natural_key)


def _is_run_dir(d: Path) -> bool:
    """True unless the folder is another entry point's (e.g. ``experiments.plan``)."""
    metrics = d / "metrics.json"
    if metrics.is_file():
        try:
            m = json.loads(metrics.read_text())
        except json.JSONDecodeError:
            return True  # a broken run of ours; reported as failed
        ok = isinstance(m, dict) and "episodes" in m and "summary" in m
        if not ok:
            log.info("skipping %s: its metrics.json is not from experiments.run", d)
        return ok
    hydra_file = d / ".hydra" / "hydra.yaml"
    if hydra_file.is_file():
        job = (_load_yaml(hydra_file).get("hydra") or {}).get("job") or {}
        if job.get("name") not in (None, "run"):
            log.info("skipping %s: a %r job", d, job.get("name"))
            return False
    return True


def _load_yaml(path: Path) -> Any:
    try:
        return yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError):
        return {}


def _overrides(d: Path) -> list[str]:
    got = _load_yaml(d / ".hydra" / "overrides.yaml")
    return [str(o) for o in got] if isinstance(got, list) else []


INCOMPLETE = "no metrics.json and no error: the run was killed or has not finished"


def _error_of(d: Path) -> str:
    """Why a run left no metrics: ``error.txt``, else the last error line of a log, else
    :data:`INCOMPLETE`."""
    err = d / ERROR_FILE
    text = err.read_text(errors="replace").strip() if err.is_file() else ""
    if text:
        return text.splitlines()[0]
    for logfile in sorted(d.glob("*.log")):
        lines = [ln for ln in logfile.read_text(errors="replace").splitlines()
                 if "[ERROR]" in ln or "Error" in ln or "Traceback" in ln]
        if lines:
            return lines[-1].split(" - ", 1)[-1].strip()
    return INCOMPLETE


def _experiment(overrides: Sequence[str]) -> str:
    for o in overrides:
        if o.startswith("experiment="):
            return o.split("=", 1)[1]
    return ""


def _launch_cwd(d: Path) -> Path:
    runtime = (_load_yaml(d / ".hydra" / "hydra.yaml").get("hydra") or {}).get("runtime") or {}
    return Path(runtime.get("cwd") or Path.cwd())


def _layout_key(cfg_maze: dict, cwd: Path) -> tuple[str, str | None]:
    path = cfg_maze.get("path")
    if path and path != "???":
        p = Path(str(path))
        return str(cfg_maze.get("name")), str(p if p.is_absolute() else cwd / p)
    return str(cfg_maze.get("name")), None


@lru_cache(maxsize=64)
def _layout(name: str, path: str | None):
    from maze import Maze

    return Maze.from_file(path) if path else Maze.named(name)


@lru_cache(maxsize=64)
def _reference(name: str, path: str | None, ball: str):
    """Shortest-path reference of a layout for a ball (the planners' default clearance)."""
    from maze.board import BALLS
    from planners.cspace import CSpace
    from planners.evaluate import Reference

    maze = _layout(name, path)
    return Reference(CSpace(maze, *maze.clearances(BALLS[ball].radius)))


def _failed_row(d: Path, name: str) -> dict:
    """What the saved config of a failed run tells about it."""
    from omegaconf import OmegaConf

    error = _error_of(d)
    row: dict[str, Any] = {"run": name, "status": "incomplete" if error == INCOMPLETE
                           else "failed", "error": error}
    cfg_file = d / ".hydra" / "config.yaml"
    if cfg_file.is_file():
        cfg = OmegaConf.load(cfg_file)

        def get(key: str):
            try:
                return OmegaConf.select(cfg, key, default=None, throw_on_missing=False)
            except Exception:  # an interpolation the saved task config cannot resolve
                return None

        path = get("maze.path")
        row.update(layout=Path(str(path)).stem if path else get("maze.name"),
                   controller=get("controller.name"), planner=get("planner.name") or NO_PLANNER,
                   sim=get("sim.ball"), seed=get("seed"), episodes=get("episodes"))
    return row


def read_run(d: Path, name: str) -> tuple[dict, list[dict]]:
    """One run folder as a ``results.csv`` row and its ``episodes.csv`` rows."""
    overrides = _overrides(d)
    metrics_file = d / "metrics.json"
    try:
        m = json.loads(metrics_file.read_text()) if metrics_file.is_file() else None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        m = None
        err = f"unreadable metrics.json: {exc}"
    else:
        err = None
    if m is not None and (d / ERROR_FILE).is_file():
        # A run that failed after its metrics (a full disk while writing its pictures, in a
        # version that wrote metrics.json first) is not a result.
        m, err = None, f"failed after its metrics.json: {_error_of(d)}"
    if m is None:
        row = _failed_row(d, name)
        if err:
            row["error"] = err
        row.update(experiment=_experiment(overrides), overrides=" ".join(overrides))
        return row, []
    cfg = m.get("config") or {}
    sim = str((cfg.get("sim") or {}).get("ball", "steel"))
    key = _layout_key(cfg.get("maze") or {}, _launch_cwd(d))
    try:
        maze = _layout(*key)
        cells, shape = int(len(maze.free_cells())), f"{maze.shape[0]}x{maze.shape[1]}"
        ref = _reference(*key, sim)
    except Exception as exc:  # the layout file moved since the run: report without lengths
        log.warning("%s: layout %s not readable now (%s); no path ratios", d, key, exc)
        cells, shape, ref = None, None, None
    planner = m.get("planner") or {}
    base = {"run": name, "layout": m.get("layout"), "layout_cells": cells,
            "controller": m.get("controller"), "planner": planner.get("name") or NO_PLANNER,
            "sim": sim, "seed": cfg.get("seed")}
    # A success ends within goal_tolerance of the goal: the ball's path is compared with the
    # shortest path to that disc, at least the shortest path minus the tolerance.
    tol = float(cfg.get("goal_tolerance") or 0.0)
    eps = []
    for e in m.get("episodes", []):
        shortest = math.nan
        if ref is not None:
            # A start or goal in the clearance band is measured from its nearest free point.
            ends = [np.asarray(e[k], float) for k in ("start", "goal")]
            snapped = [p if ref.cs.is_free(p) else ref.cs.nearest_free(p) for p in ends]
            shortest = float(ref.lengths(snapped[0][None], snapped[1][None])[0]) + sum(
                float(np.linalg.norm(p - q)) for p, q in zip(ends, snapped, strict=True))
        to_disc = shortest - tol
        ok = bool(e.get("success")) and np.isfinite(shortest) and to_disc > 0
        planned = e.get("planned_length_m")
        eps.append({
            **base, "episode": e.get("episode"), "success": bool(e.get("success")),
            "time_to_goal_s": e.get("time_to_goal_s"), "path_length_m": e.get("path_length_m"),
            "planned_length_m": planned, "shortest_m": shortest,
            "path_ratio": e["path_length_m"] / to_disc if ok else math.nan,
            "plan_ratio": planned / shortest if ok and planned is not None else math.nan,
            "wall_hits": e.get("wall_hits"), "replans": e.get("replans"), "falls": e.get("falls"),
            "arrival_speed_mps": e.get("arrival_speed_mps"), "reason": e.get("reason") or "",
        })
    s = m.get("summary") or {}
    n = max(len(eps), 1)
    ep = pd.DataFrame(eps, columns=EPISODE_COLUMNS)
    timings = d / "timings.json"
    try:
        build_s = json.loads(timings.read_text()).get("planner_build_s") \
            if timings.is_file() else planner.get("build_s")  # (older runs: in the metrics)
    except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
        build_s = None
    row = {
        **base, "status": "ok", "error": "", "experiment": _experiment(overrides),
        "overrides": " ".join(overrides), "layout_shape": shape, "episodes": len(eps),
        "success_rate": s.get("success_rate"),
        "median_time_to_goal_s": s.get("median_time_to_goal_s"),
        "median_arrival_speed_mps": s.get("median_arrival_speed_mps"),
        "wall_hits_per_episode": s.get("wall_hits", 0) / n,
        "replans_per_episode": s.get("replans", 0) / n, "falls": s.get("falls"),
        "no_plan": int(ep["reason"].str.startswith("no plan").sum()),
        "path_ratio": float(ep["path_ratio"].median()) if ep["path_ratio"].notna().any()
        else math.nan,
        "plan_ratio": float(ep["plan_ratio"].median()) if ep["plan_ratio"].notna().any()
        else math.nan,
        "graph_nodes": planner.get("nodes"), "graph_edges": planner.get("edges"),
        "build_ms": float(build_s) * 1000.0 if isinstance(build_s, int | float) else None,
    }
    return row, eps


def collect(roots: Iterable[str | Path]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(runs, episodes)`` tables of every run under ``roots`` (columns as in the csv files)."""
    roots = [Path(r) for r in roots]
    runs, episodes = [], []
    for d in find_runs(roots):
        row, eps = read_run(d, _display_name(d, roots))
        runs.append(row)
        episodes += eps
    return (pd.DataFrame(runs, columns=RUN_COLUMNS),
            pd.DataFrame(episodes, columns=EPISODE_COLUMNS))


def _base(roots: Sequence[Path]) -> Path:
    """The folder run names are relative to: the root, or the roots' common parent."""
    if len(roots) == 1:
        return roots[0].resolve()
    return Path(os.path.commonpath([r.resolve() for r in roots]))


def _display_name(d: Path, roots: Sequence[Path]) -> str:
    try:
        return str(d.resolve().relative_to(_base(roots)))
    except ValueError:
        return str(d)


def _run_folder(name: str, roots: Sequence[Path]) -> Path:
    """The folder of a run named by :func:`_display_name`."""
    return _base(roots) / name


# ---------------------------------------------------------------------------- summarising
def group_keys(runs: pd.DataFrame) -> list[str]:
    """The columns that name an agent: planner and controller, and sim when it varies."""
    keys = ["planner", "controller"]
    if runs["sim"].nunique(dropna=True) > 1:
        keys.append("sim")
    return keys


def _per_seed(episodes: pd.DataFrame, runs: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """One row per agent and seed, episodes pooled over layouts."""
    ep = episodes.copy()
    for col in ("time_to_goal_s", "arrival_speed_mps", "path_ratio", "wall_hits", "replans"):
        ep[col] = pd.to_numeric(ep[col], errors="coerce")
    ep["success"] = ep["success"].astype(bool)
    ok = ep[ep["success"]]
    by = [*keys, "seed"]
    out = ep.groupby(by, dropna=False).agg(
        success_rate=("success", "mean"), wall_hits=("wall_hits", "mean"),
        replans=("replans", "mean"), episodes=("success", "size"))
    med = ok.groupby(by, dropna=False).agg(
        median_time_to_goal_s=("time_to_goal_s", "median"),
        arrival_speed_mps=("arrival_speed_mps", "median"), path_ratio=("path_ratio", "median"))
    done = runs[runs["status"] == "ok"].copy()
    for col in ("graph_nodes", "build_ms"):
        done[col] = pd.to_numeric(done[col], errors="coerce")
    graph = done.groupby(by, dropna=False).agg(graph_nodes=("graph_nodes", "mean"),
                                              build_ms=("build_ms", "mean"))
    return out.join(med).join(graph).reset_index()


def summary_table(runs: pd.DataFrame, episodes: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard deviation over seeds of every metric of :data:`TABLE`, per agent.

    Returns:
        One row per agent (``group_keys``) with ``<metric>`` (mean over seeds), ``<metric>_sd``,
        ``seeds``, ``runs``, ``failed_runs`` and ``episodes``.
    """
    keys = group_keys(runs)
    counts = runs.assign(failed=runs["status"] != "ok").groupby(keys, dropna=False).agg(
        runs=("run", "size"), failed_runs=("failed", "sum"))
    if episodes.empty:
        return counts.reset_index()
    seeds = _per_seed(episodes, runs, keys)
    metrics = [m for m, _, _ in TABLE]
    g = seeds.groupby(keys, dropna=False)
    mean = g[metrics].mean()
    sd = g[metrics].std(ddof=1).fillna(0.0).add_suffix("_sd")
    extra = g.agg(seeds=("seed", "nunique"), episodes=("episodes", "sum"))
    table = mean.join(sd).join(extra).join(counts, how="outer").reset_index()
    return table.sort_values(keys, key=lambda s: s.astype(str)).reset_index(drop=True)


def success_by_layout(runs: pd.DataFrame, episodes: pd.DataFrame) -> pd.DataFrame:
    """Success rate per agent (rows) and layout (columns, by size), episodes pooled over seeds."""
    if episodes.empty:
        return pd.DataFrame()
    keys = group_keys(runs)
    ep = episodes.assign(success=episodes["success"].astype(bool))
    table = ep.pivot_table(index=keys, columns="layout", values="success", aggfunc="mean")
    order = (ep.groupby("layout")["layout_cells"].first().sort_values(kind="stable").index)
    return table[[c for c in order if c in table.columns]]


def _cell(mean, sd, fmt: str) -> str:
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "–"
    if fmt == "pct":
        return f"{mean:.0%} ± {sd * 100:.0f}" if sd else f"{mean:.0%}"
    return f"{mean:{fmt}} ± {sd:{fmt}}" if sd else f"{mean:{fmt}}"


def _md_table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def to_markdown(runs: pd.DataFrame, episodes: pd.DataFrame, sources: Sequence[str] = (),
                figures: Sequence[str] = ()) -> str:
    """The ``results.md`` text."""
    keys = group_keys(runs)
    table = summary_table(runs, episodes)
    n_ok = int((runs["status"] == "ok").sum())
    seeds = sorted(int(s) for s in runs["seed"].dropna().unique())
    layouts = sorted(str(x) for x in runs["layout"].dropna().unique())
    out = ["# Results", ""]
    if sources:
        out += [f"Runs under {', '.join(f'`{s}`' for s in sources)}: {len(runs)} runs "
                f"({n_ok} finished, {len(runs) - n_ok} failed), {len(episodes)} episodes; "
                f"layouts {', '.join(layouts)}; seeds {', '.join(map(str, seeds))}.", ""]
    out += ["Each cell: mean ± standard deviation over seeds; per seed, the episodes of all "
            "layouts are pooled. Time to goal, arrival speed and path ratio are medians over "
            "successful episodes; path ratio = ball path / (shortest collision-free path - goal "
            "tolerance). "
            "Graph nodes and build time are means over layouts.", ""]
    head = [k for k in keys] + [h for _, h, _ in TABLE] + ["runs (failed)"]
    rows = []
    for _, r in table.iterrows():
        cells = [str(r[k]) for k in keys]
        for col, _, fmt in TABLE:
            cells.append(_cell(r.get(col), r.get(f"{col}_sd", 0.0), fmt))
        failed = int(r.get("failed_runs", 0) or 0)
        cells.append(f"{int(r['runs'])}" + (f" ({failed})" if failed else ""))
        rows.append(cells)
    out += [_md_table(head, rows), ""]
    per_layout = success_by_layout(runs, episodes)
    if not per_layout.empty:
        out += ["## Success rate per layout", "",
                "Episodes pooled over seeds; layouts ordered by free cells.", ""]
        head = list(per_layout.index.names) + list(per_layout.columns)
        rows = [[*map(str, idx if isinstance(idx, tuple) else (idx,)),
                 *("–" if pd.isna(v) else f"{v:.0%}" for v in vals)]
                for idx, vals in zip(per_layout.index, per_layout.to_numpy(), strict=True)]
        out += [_md_table(head, rows), ""]
    failed = runs[runs["status"] != "ok"]
    out += ["## Failed runs", ""]
    if failed.empty:
        out += ["None.", ""]
    else:
        rows = [[f"`{r.run}`", f"`{r.overrides}`" if r.overrides else "", str(r.error)
                 .replace("|", "\\|")] for r in failed.itertuples()]
        out += [_md_table(["run", "overrides", "error"], rows), ""]
    if figures:
        out += ["## Figures", ""] + [f"![{Path(f).stem}]({Path(f).name})" for f in figures] + [""]
    return "\n".join(out)


# ---------------------------------------------------------------------------- plots
# The drawing lives in experiments.charts; these gather what each chart shows.
def _labels(table: pd.DataFrame, keys: list[str]) -> list[str]:
    return [" + ".join(str(r[k]) for k in keys) for _, r in table.iterrows()]


def plot_bars(runs: pd.DataFrame, episodes: pd.DataFrame, path: str | Path | None = None,
              dpi: int = 100):
    """Horizontal bars per agent: success, time to goal, wall hits, path ratio, coloured by
    controller (a legend names the colours); error bars (sd over seeds) only with 2+ seeds.

    Returns:
        The matplotlib figure (also saved to ``path`` when given).
    """
    from experiments import charts

    keys = group_keys(runs)
    table = summary_table(runs, episodes)
    seeds = int(table["seeds"].max()) if "seeds" in table and table["seeds"].notna().any() \
        else 0
    for col, _ in charts.BAR_PANELS:
        if col not in table:
            table[col] = np.nan
    return charts.bars(table, _labels(table, keys), table["controller"].astype(str).tolist(),
                       seeds, path, dpi)


def plot_success_vs_size(runs: pd.DataFrame, episodes: pd.DataFrame,
                         path: str | Path | None = None, dpi: int = 100):
    """Success rate against layout size, one line per agent, sd over seeds (2+ seeds).

    Layouts are placed in order of their free cells, evenly spaced (sizes of the built-in
    layouts cluster near 100 cells), and labelled with their cell counts.
    """
    from experiments import charts

    keys = group_keys(runs)
    lines, layouts = [], []
    if not episodes.empty:
        ep = episodes.assign(success=episodes["success"].astype(bool))
        per_seed = ep.groupby([*keys, "layout", "layout_cells", "seed"], dropna=False)[
            "success"].mean().reset_index()
        stats = per_seed.groupby([*keys, "layout", "layout_cells"], dropna=False)["success"].agg(
            ["mean", "std"]).reset_index()
        sizes = stats.drop_duplicates("layout").sort_values(["layout_cells", "layout"])
        rank = {name: i for i, name in enumerate(sizes["layout"])}
        layouts = [(str(r.layout), int(r.layout_cells)) for r in sizes.itertuples()]
        for agent, g in stats.groupby(keys, dropna=False, sort=True):
            g = g.sort_values("layout_cells")
            name = " + ".join(map(str, agent if isinstance(agent, tuple) else (agent,)))
            lines.append((name, g["layout"].map(rank).to_numpy(), g["mean"].to_numpy(),
                          g["std"].to_numpy(dtype=float)))
    return charts.success_vs_size(lines, layouts, path, dpi)


def plot_trajectory_grid(runs: pd.DataFrame, roots: Sequence[str | Path],
                         path: str | Path | None = None, dpi: int = 100, max_rows: int = 8,
                         max_cols: int = 6, where: dict[str, str] | None = None):
    """First episode of each agent (rows) on each layout (columns), at the lowest seed.

    Larger grids are split into pages of ``max_rows`` x ``max_cols`` panels
    (``trajectories.png``, ``trajectories_2.png``, ...), so each thumbnail stays readable.
    ``where`` keeps only runs whose columns equal the given values (e.g. ``{"planner":
    "convex"}``).

    Returns:
        The first page's figure.
    """
    import matplotlib.image as mpimg

    from experiments import charts

    keys = group_keys(runs)
    for col, value in (where or {}).items():
        if col not in runs:
            raise ValueError(f"--grid-where: no column {col!r}; columns: {', '.join(runs)}")
        runs = runs[runs[col].astype(str) == str(value)]
    seed = runs["seed"].dropna().min() if runs["seed"].notna().any() else None
    pick = runs if seed is None else runs[runs["seed"] == seed]
    agents = sorted({tuple(str(r[k]) for k in keys) for _, r in pick.iterrows()})
    by_size = pick.sort_values("layout_cells", na_position="last")
    layouts = list(dict.fromkeys(str(x) for x in by_size["layout"].dropna()))
    roots = [Path(x) for x in roots]
    cells: dict[tuple[int, int], Any] = {}
    for i, agent in enumerate(agents):
        for j, layout in enumerate(layouts):
            match = pick[(pick["layout"].astype(str) == layout)
                         & np.logical_and.reduce([pick[k].astype(str) == v
                                                  for k, v in zip(keys, agent, strict=True)])]
            if match.empty:
                continue
            r = match.iloc[0]
            picture = _run_folder(str(r["run"]), roots) / "trajectory.png"
            if r["status"] != "ok" or not picture.is_file():
                cells[(i, j)] = "failed"
                continue
            try:
                image = mpimg.imread(picture)
            except (OSError, ValueError, SyntaxError) as exc:  # a cut-short or empty picture
                log.warning("%s: unreadable picture (%s); its panel is left empty", picture, exc)
                cells[(i, j)] = "no picture"
                continue
            cells[(i, j)] = charts.first_panel(image, int(r["episodes"] or 1))
    pages = charts.thumbnail_grid(cells, agents, layouts, None, dpi, max_rows=max_rows,
                                  max_cols=max_cols)
    if path is not None:
        path = Path(path)
        for k, fig in enumerate(pages):  # each page complete or not at all
            target = path if k == 0 else path.with_name(f"{path.stem}_{k + 1}{path.suffix}")
            save_figure(fig, target, dpi=dpi, bbox_inches="tight")
    import matplotlib.pyplot as plt

    for fig in pages[1:]:
        plt.close(fig)
    return pages[0]


# ---------------------------------------------------------------------------- the report
def write_report(roots: Sequence[str | Path], out: str | Path | None = None,
                 dpi: int = 100, grid_where: dict[str, str] | None = None) -> dict[str, Path]:
    """Write the csv files, ``results.md`` and the plots; return their paths by name.

    ``grid_where`` filters the runs of ``trajectories.png`` (see :func:`plot_trajectory_grid`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    roots = [Path(r) for r in roots]
    out = Path(out) if out is not None else roots[0]
    out.mkdir(parents=True, exist_ok=True)
    runs, episodes = collect(roots)
    paths = {"results.csv": out / "results.csv", "episodes.csv": out / "episodes.csv"}
    for name, table in (("results.csv", runs), ("episodes.csv", episodes)):
        with atomic_file(paths[name], "w") as f:
            table.to_csv(f, index=False)
    figures = []
    for name, plot in (("bars.png", lambda p: plot_bars(runs, episodes, p, dpi)),
                       ("trajectories.png", lambda p: plot_trajectory_grid(runs, roots, p, dpi,
                                                                   where=grid_where)),
                       ("success_vs_size.png",
                        lambda p: plot_success_vs_size(runs, episodes, p, dpi))):
        if name == "trajectories.png":  # pages, each written atomically
            plt.close(plot(out / name))
        else:
            with atomic_file(out / name, by_name=True) as tmp:
                plt.close(plot(tmp))
        paths[name] = out / name
        figures.append(name)
    paths["results.md"] = write_text(out / "results.md", to_markdown(
        runs, episodes, [str(r) for r in roots], figures))
    return paths


# ---------------------------------------------------------------------------- training sweeps
def training_results(sweep_dir: str | Path) -> list[dict]:
    """The ``result.json`` of every training run under ``sweep_dir`` (a ``-m`` sweep of
    ``experiments.train``), in path order.

    Raises:
        FileNotFoundError: no ``result.json`` under ``sweep_dir``.
    """
    files = sorted(Path(sweep_dir).rglob("result.json"))
    if not files:
        raise FileNotFoundError(f"{sweep_dir}: no result.json of a training run under it")
    return [json.loads(f.read_text()) for f in files]


def replace_between(text: str, table: str, start: str, end: str) -> str:
    """``text`` with the part between the markers ``start`` and ``end`` replaced by ``table``
    (a generated table kept inside a docs page).

    Raises:
        ValueError: the markers are missing or out of order.
    """
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no {start} ... {end} markers")
    return text[:i + len(start)] + "\n" + table + "\n" + text[j:]


def seed_cells(seeds: dict) -> tuple[str, str]:
    """A table's two cells for a success measured per seed (``{seed: share}``): the mean with
    the standard deviation across seeds (``"75% ± 7%"``; the mean alone for one seed) and the
    seeds' values in seed order (``"82% / 68% / 76%"``)."""
    vals = np.array([seeds[k] for k in sorted(seeds)], dtype=float)
    sd = f" ± {vals.std(ddof=1):.0%}" if len(vals) > 1 else ""
    return f"{vals.mean():.0%}{sd}", " / ".join(f"{v:.0%}" for v in vals)
