"""Sweeps: one point of every experiment file runs; a local multirun with a crashing point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser

from experiments.results import write_report
from experiments.runner import run

REPO = Path(__file__).resolve().parents[2]
CONFIGS = REPO / "configs"
EXPERIMENTS = sorted(p.stem for p in (CONFIGS / "experiment").glob("*.yaml"))
TINY = ["episodes=1", "max_steps=150", "progress=false"]
GROUPS = ("maze", "controller", "sim", "planner")
# A corridor with a bend: the planners must go round the wall block.
LAYOUT = "#######\n#S....#\n#.###.#\n#....G#\n#######\n"
_SWEEPS: dict[Path, Path] = {}


def first_point(params) -> list[str]:
    """The overrides of the first job of a ``hydra.sweeper.params`` sweep."""
    parsed = OverridesParser.create().parse_overrides([f"{k}={v}" for k, v in params.items()])
    return [f"{o.get_key_element()}={next(iter(o.sweep_string_iterator()))}" for o in parsed]


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_first_point_of_every_experiment_runs(tmp_path, name):
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
            full = compose("run", overrides=[f"experiment={name}"], return_hydra_config=True)
            point = first_point(full.hydra.sweeper.params)
            overrides = [f"experiment={name}", *point, *TINY]
            probe = compose("run", overrides=overrides, return_hydra_config=True)
            if "n_commands" in probe.controller:  # a coarse dynamics model, learnt in seconds
                overrides.append("controller.n_commands=300")
            cfg = compose("run", overrides=overrides)
    finally:
        GlobalHydra.instance().clear()
    result = run(cfg, out_dir=tmp_path, verbose=False)
    assert (tmp_path / "metrics.json").is_file() and len(result["episodes"]) == 1
    choices = probe.hydra.runtime.choices
    for item in point:
        key, value = item.lstrip("+").split("=", 1)
        if key in GROUPS:
            assert choices[key] == value
        else:
            assert str(cfg[key]) == value
    if "maze" in choices:
        assert result["layout"] == choices["maze"]
    if "controller" in choices:
        assert result["controller"] == choices["controller"]
    planner = cfg.get("planner")
    assert (result["planner"] is None) == (planner is None)
    if planner is not None:
        assert result["planner"]["name"] == planner.name and result["planner"]["nodes"] > 0


def tiny_sweep(base: Path) -> Path:
    """A 2 x 2 local multirun (one layout axis has a missing file); run once per session."""
    if base in _SWEEPS:
        return _SWEEPS[base]
    layout = base / "bend.txt"
    layout.write_text(LAYOUT)
    out = base / "multirun"
    cmd = [sys.executable, "-m", "experiments.run", "-m", "hydra/launcher=local",
           "maze=file", f"maze.path={layout},/nonexistent.txt", "+planner=convex,astar",
           "controller=direction", "episodes=2", "max_steps=300", "random_start_goal=true",
           "progress=false", f"hydra.sweep.dir={out}"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    # Hydra runs every job of the batch, then exits non-zero for the failed ones.
    assert proc.returncode != 0, proc.stdout + proc.stderr
    assert "/nonexistent.txt" in proc.stderr
    (out / "launch.log").write_text(proc.stdout + proc.stderr)
    write_report([out])
    _SWEEPS[base] = out
    return out


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    return tiny_sweep(tmp_path_factory.getbasetemp())


def test_local_multirun_writes_one_folder_per_point(sweep):
    jobs = sorted(p for p in sweep.iterdir() if p.is_dir() and p.name[0].isdigit())
    # numbered in order and named by what ran (layout file stem, planner, controller, seed)
    assert [p.name.split("-", 1)[0] for p in jobs] == ["0", "1", "2", "3"]
    assert {p.name.split("-", 1)[1] for p in jobs} == {
        f"{layout}-{planner}-direction-s0" for layout in ("bend", "nonexistent")
        for planner in ("convex", "astar")}
    for job in jobs:
        assert (job / ".hydra" / "overrides.yaml").is_file()
    finished = [j for j in jobs if (j / "metrics.json").is_file()]
    assert len(finished) == 2
    for job in finished:
        metrics = json.loads((job / "metrics.json").read_text())
        assert metrics["layout"] == "bend" and len(metrics["episodes"]) == 2
        assert list((job / "tb").rglob("events.out.tfevents.*"))


def test_report_lists_every_point_and_the_crashed_ones_as_failed(sweep):
    runs = pd.read_csv(sweep / "results.csv")
    assert len(runs) == 4
    for col in ("run", "status", "error", "overrides", "layout", "layout_cells", "controller",
                "planner", "sim", "seed", "episodes", "success_rate", "median_time_to_goal_s",
                "wall_hits_per_episode", "replans_per_episode", "median_arrival_speed_mps",
                "graph_nodes", "build_ms", "path_ratio"):
        assert col in runs.columns
    ok = runs[runs["status"] == "ok"]
    failed = runs[runs["status"] == "failed"]
    assert sorted(ok["planner"]) == ["astar", "convex"] and len(failed) == 2
    assert (ok["layout_cells"] == 12).all() and (ok["graph_nodes"] > 0).all()
    assert ok["success_rate"].between(0, 1).all()
    for r in failed.itertuples():
        assert "/nonexistent.txt" in r.error and "/nonexistent.txt" in r.overrides
        assert r.controller == "direction" and r.planner in ("convex", "astar")
    text = (sweep / "results.md").read_text()
    failed_part = text.split("## Failed runs")[1]
    for r in failed.itertuples():
        assert f"`{r.run}`" in failed_part
    assert "| convex | direction |" in text and "| astar | direction |" in text
    episodes = pd.read_csv(sweep / "episodes.csv")
    assert len(episodes) == 4 and set(episodes["run"].astype(str)) == set(ok["run"].astype(str))
    for name in ("bars.png", "trajectories.png", "success_vs_size.png"):
        assert (sweep / name).stat().st_size > 5000


def test_a_sweep_shows_its_overall_progress(sweep):
    text = (sweep / "launch.log").read_text()
    assert "sweep of 4 jobs" in text
    for n in range(1, 5):
        assert f"job {n} of 4 started" in text
    assert "4 of 4 done" in text
    assert text.count("finished (ok)") == 2 and text.count("finished (failed)") == 2


def _jobs(overrides: list[str]) -> list[list[str]]:
    """The jobs Hydra's basic sweeper makes of a multirun command line."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
            cfg = compose("run", overrides=[o for o in overrides if "," not in o],
                          return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()]
    parsed = OverridesParser.create().parse_overrides(params + overrides)
    return BasicSweeper.split_arguments(parsed, None)[0]


def test_the_documented_sweep_subset_runs_only_the_named_controllers():
    from experiments.callbacks import sweep_size

    docs = (REPO / "docs" / "experiments.md").read_text()
    command = "python -m experiments.run -m experiment=controllers controller=pid,mpc"
    assert command in docs
    jobs = _jobs(["experiment=controllers", "controller=pid,mpc"])
    assert len(jobs) == 2 * 5 * 3
    assert {o for job in jobs for o in job if o.startswith("controller=")} == {
        "controller=pid", "controller=mpc"}
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
            cfg = compose("run", overrides=["experiment=controllers"], return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    cfg.hydra.overrides.task = ["experiment=controllers", "controller=pid,mpc"]
    assert sweep_size(cfg) == 30


def test_the_old_subset_form_is_refused_by_hydra():
    cmd = [sys.executable, "-m", "experiments.run", "-m", "experiment=controllers",
           "hydra.sweeper.params.controller=pid,mpc", "hydra/launcher=basic", "--cfg", "job"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0  # why the README shows controller=pid,mpc instead
