"""Result files and run folder names (experiments/io.py)."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from hydra import compose, initialize
from hydra.core.global_hydra import GlobalHydra

from experiments.io import check_writable, run_name, write_error, write_json


def _hydra_dirs(config: str, overrides: list[str]) -> tuple[str, str]:
    GlobalHydra.instance().clear()
    try:
        with initialize(version_base="1.3", config_path="../../configs"):
            cfg = compose(config, overrides=overrides, return_hydra_config=True)
            return str(cfg.hydra.run.dir), str(cfg.hydra.sweep.dir)
    finally:
        GlobalHydra.instance().clear()


@pytest.mark.parametrize(("config", "overrides", "name"), [
    ("run", [], "classic-flat-cmpc-s0"),
    ("run", ["+planner=convex", "controller=pid", "maze=wooden", "seed=3"],
     "wooden-convex-pid-s3"),
    ("run", ["maze=file", "maze.path=boards/my board.yaml"], "my_board-flat-cmpc-s0"),
    ("train", [], "local-ddpg-s0"),
    ("train", ["task=flat", "rl=ddpg_reference", "seed=2"], "flat-ddpg_reference-s2"),
])
def test_run_folders_say_what_ran_and_end_with_this_process(config, overrides, name):
    run_dir, sweep_dir = _hydra_dirs(config, overrides)
    prefix = f"outputs/{config}/{name}/"
    assert run_dir.startswith(prefix)
    stamp = run_dir[len(prefix):]
    assert len(stamp) == len("2026-01-01_00-00-00") + 1 + len(str(os.getpid()))
    assert stamp.endswith(f"-{os.getpid()}")  # two processes never share a folder
    assert sweep_dir.endswith(f"-{os.getpid()}")


def test_the_name_of_a_config_without_a_seed_or_planner():
    from omegaconf import OmegaConf

    assert run_name(OmegaConf.create({"maze": {"name": "open"}, "controller": {"name": "x/y"},
                                      "seed": None})) == "open-flat-x_y-s-none"


def test_json_results_hold_plain_numbers_and_no_nan(tmp_path):
    path = write_json(tmp_path / "m.json", {"a": np.float32(0.5), "b": math.nan,
                                            "c": [np.int64(3), math.inf], "d": np.arange(2)})
    assert json.loads(path.read_text()) == {"a": 0.5, "b": None, "c": [3, None], "d": [0, 1]}


def test_error_txt_starts_with_the_cause(tmp_path):
    try:
        raise ValueError("episodes: must be an integer >= 1, got 0")
    except ValueError as exc:
        path = write_error(tmp_path / "run", exc)
    text = path.read_text()
    assert text.startswith("ValueError: episodes: must be an integer >= 1, got 0\n\nTraceback")


def test_a_folder_that_cannot_be_written_is_named(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OSError, match=r"export=.*f/p.pt: cannot write into"):
        check_writable(tmp_path / "f" / "p.pt", "export")
    assert check_writable(tmp_path / "new" / "p.pt", "export").parent.is_dir()
    assert list((tmp_path / "new").iterdir()) == []  # the probe is gone
