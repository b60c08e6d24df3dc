"""experiments.plan: its folder, what it prints, and its bad options."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.config import ConfigError
from experiments.plan import plan

REPO = Path(__file__).resolve().parents[2]


def test_plan_prints_where_it_wrote(tmp_path):
    out = tmp_path / "plan"
    proc = subprocess.run([sys.executable, "-m", "experiments.plan", "+planner=convex",
                           "n_pairs=20", f"hydra.run.dir={out}"], cwd=REPO, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for name in ("graph.png", "graph.json", "metrics.json"):
        assert str(out / name) in proc.stdout and (out / name).is_file()
    assert json.loads((out / "metrics.json").read_text())["pairs"] == 20


@pytest.mark.parametrize(("override", "named"), [
    ("n_pairs=-1", "n_pairs: must be an integer >= 1, got -1"),
    ("seed=abc", "seed: must be an integer >= 0, got 'abc'"),
    ("clearance=0", "clearance: must be a finite number > 0.0, got 0"),
    ("maze=file", "maze=file needs maze.path=<file>"),
    ("planner.clearance=-1", "planner.clearance: must be a finite number > 0.0, got -1"),
])
def test_bad_plan_options_are_named(compose_cfg, tmp_path, override, named):
    cfg = compose_cfg("plan", ["+planner=convex", override])
    with pytest.raises(ConfigError) as err:
        plan(cfg, tmp_path)
    assert named in str(err.value)


def test_no_planner_is_refused_with_the_known_ones(compose_cfg, tmp_path):
    with pytest.raises(ConfigError, match=r"add one, e.g. \+planner=convex \(known: astar"):
        plan(compose_cfg("plan", []), tmp_path)


def test_the_planner_clearance_needs_no_plus(compose_cfg, tmp_path):
    """``planner.clearance=`` (as the docs write it) sets the planner's clearance."""
    metrics = plan(compose_cfg("plan", ["+planner=convex", "planner.clearance=0.008",
                                        "n_pairs=5", "maze=open"]), tmp_path)
    graph = json.loads((tmp_path / "graph.json").read_text())
    assert graph["cspace"]["clearance"] == 0.008 and metrics["pairs"] == 5
