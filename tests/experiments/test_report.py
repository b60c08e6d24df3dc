"""experiments.report and its library experiments.results: gathering runs, failed runs,
spreads over seeds, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from hydra.core.utils import JobReturn, JobStatus
from omegaconf import OmegaConf

from experiments import report, results
from experiments.callbacks import RecordFailure
from experiments.runner import run
from maze import Maze

TINY = ["controller=direction", "+planner=convex", "maze=rooms", "episodes=3",
        "max_steps=800", "random_start_goal=true", "progress=false"]


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """Two real runs (seeds 0, 1), one crashed run, one folder of another entry point."""
    from hydra import compose, initialize
    from hydra.core.global_hydra import GlobalHydra

    root = tmp_path_factory.mktemp("sweep")
    GlobalHydra.instance().clear()
    with initialize(version_base="1.3", config_path="../../configs"):
        for seed in (0, 1):
            run(compose("run", overrides=[*TINY, f"seed={seed}"]), out_dir=root / str(seed),
                verbose=False)
        bad = compose("run", overrides=["maze=file", "maze.path=/gone/layout.txt", *TINY[:2]],
                      return_hydra_config=True)
    GlobalHydra.instance().clear()
    crashed = root / "2"
    (crashed / ".hydra").mkdir(parents=True)
    (crashed / ".hydra" / "overrides.yaml").write_text(
        "- maze=file\n- maze.path=/gone/layout.txt\n- controller=direction\n")
    task = OmegaConf.masked_copy(bad, [k for k in bad if k != "hydra"])
    OmegaConf.save(task, crashed / ".hydra" / "config.yaml")
    try:
        Maze.from_file("/gone/layout.txt")
    except ValueError as exc:
        error = exc
    ret = JobReturn(status=JobStatus.FAILED)
    ret._return_value = error
    bad.hydra.runtime.output_dir = str(crashed)
    RecordFailure().on_job_end(config=bad, job_return=ret)
    other = root / "plan"
    other.mkdir()
    (other / "metrics.json").write_text(json.dumps({"planner": "convex", "pair_success": 1.0}))
    return root


def test_collect_lists_finished_and_crashed_runs(sweep_dir):
    runs, episodes = results.collect([sweep_dir])
    assert list(runs["run"]) == ["0", "1", "2"]  # the experiments.plan folder is not a run
    assert list(runs["status"]) == ["ok", "ok", "failed"]
    crashed = runs.iloc[2]
    assert "/gone/layout.txt" in crashed["error"] and "LayoutError" in crashed["error"]
    assert crashed["layout"] == "layout" and crashed["controller"] == "direction"
    assert "maze.path=/gone/layout.txt" in crashed["overrides"]
    assert len(episodes) == 6 and set(episodes["run"]) == {"0", "1"}
    rooms = Maze.named("rooms")
    assert (runs["layout_cells"].iloc[:2] == len(rooms.free_cells())).all()


def test_path_ratio_is_never_shorter_than_the_shortest_path(sweep_dir):
    _, episodes = results.collect([sweep_dir])
    ok = episodes[episodes["success"]]
    assert len(ok) >= 2
    # The ball can't beat the shortest collision-free path (a pixel of raster slack allowed).
    assert (ok["path_ratio"] > 0.97).all() and (ok["plan_ratio"] > 0.97).all()
    assert (ok["shortest_m"] > 0).all()
    assert episodes.loc[~episodes["success"], "path_ratio"].isna().all()


def test_summary_is_mean_and_spread_over_seeds(sweep_dir):
    runs, episodes = results.collect([sweep_dir])
    table = results.summary_table(runs, episodes)
    row = table[(table["planner"] == "convex") & (table["controller"] == "direction")].iloc[0]
    per_seed = runs.iloc[:2]["success_rate"].to_numpy(float)  # one layout: a run is a seed
    assert row["seeds"] == 2 and row["runs"] == 3 and row["failed_runs"] == 1
    assert row["success_rate"] == pytest.approx(per_seed.mean())
    assert row["success_rate_sd"] == pytest.approx(np.std(per_seed, ddof=1))
    hits = episodes.groupby("seed")["wall_hits"].mean().to_numpy(float)
    assert row["wall_hits"] == pytest.approx(hits.mean())
    assert row["graph_nodes"] == pytest.approx(runs.iloc[:2]["graph_nodes"].mean())


def test_markdown_and_files(sweep_dir, tmp_path):
    paths = results.write_report([sweep_dir], out=tmp_path)
    text = paths["results.md"].read_text()
    assert "| convex | direction |" in text
    failed = text.split("## Failed runs")[1]
    assert "`2`" in failed and "/gone/layout.txt" in failed
    assert len(pd.read_csv(paths["results.csv"])) == 3
    for name in ("bars.png", "trajectories.png", "success_vs_size.png"):
        assert paths[name].stat().st_size > 5000


def test_a_folder_without_runs_is_refused_by_name(tmp_path, capsys):
    empty = tmp_path / "nothing_here"
    empty.mkdir()
    (empty / "notes.txt").write_text("not a run")
    with pytest.raises(results.NoRuns, match="nothing_here: no runs found"):
        results.collect([empty])
    with pytest.raises(ValueError, match="missing_dir: no such directory"):
        results.collect([tmp_path / "missing_dir"])
    with pytest.raises(SystemExit) as exit_:
        report.main([str(empty)])
    assert exit_.value.code == 2 and "nothing_here: no runs found" in capsys.readouterr().err


def test_cell_format():
    assert results._cell(0.5, 0.1, "pct") == "50% ± 10"
    assert results._cell(math.nan, 0.0, ".2f") == "–"
    assert results._cell(1.234, 0.0, ".2f") == "1.23"


def test_incomplete_runs_are_listed_apart_and_a_cut_picture_does_not_stop_the_report(
        sweep_dir, tmp_path, capsys):
    import shutil

    root = tmp_path / "sweep"
    shutil.copytree(sweep_dir / "0", root / "0")
    (root / "0" / "trajectory.png").write_bytes(b"")  # a picture cut short by a full disk
    shutil.copytree(sweep_dir / "1", root / "1")
    (root / "1" / "error.txt").write_text("OSError: [Errno 28] No space left on device\n")
    killed = root / "2" / ".hydra"  # a job killed before it wrote anything
    killed.mkdir(parents=True)
    (killed / "overrides.yaml").write_text("- seed=2\n")
    assert report.main([str(root)]) == 0
    out = capsys.readouterr().out
    assert "3 runs, 1 failed, 1 incomplete (skipped)" in out
    assert "incomplete: 2: no metrics.json and no error" in out
    runs = pd.read_csv(root / "results.csv")
    status = dict(zip(runs["run"].astype(str), runs["status"], strict=True))
    assert status == {"0": "ok", "1": "failed", "2": "incomplete"}
    assert "failed after its metrics.json: OSError" in runs.loc[runs["run"] == 1, "error"].item()
    episodes = pd.read_csv(root / "episodes.csv")
    assert set(episodes["run"].astype(str)) == {"0"}  # only the complete run's episodes count
    assert (root / "trajectories.png").stat().st_size > 1000
    assert not list(root.glob(".*.tmp*"))
