"""The sim-to-real benchmark's parts (experiments/bench_sim2real.py) and docs/sim2real.md."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from experiments import bench_sim2real as b
from maze.perturb import Perturbation

DOC = Path(__file__).resolve().parents[2] / "docs" / "sim2real.md"


def test_every_level_is_a_valid_perturbation_and_the_levels_grow():
    for key, levels in b.LEVELS.items():
        assert len(levels) == 3 and key in b.UNITS
        for lv in range(3):
            assert Perturbation.of(b.level_perturb(key, lv)) is not None
        size = [abs(np.ravel(v)[0] - (1.0 if key.endswith("_scale") else 0.0)) for v in levels]
        assert size[0] < size[1] < size[2], key  # mild, middle, strong


def test_recovery_time_is_when_the_error_is_back_and_stays():
    dt, k0 = 0.01, int(b.CHANGE_S / 0.01)
    nominal = np.full(2000, 1e-3)
    err = nominal.copy()
    err[k0:k0 + 400] = 5e-3  # four bad seconds after the change
    t = b.recovery_time(err, nominal, dt)
    # back once the 2-s window has left the bad stretch, i.e. 4 s + about 1.5 s of window
    assert 4.0 < t < 4.0 + b.WINDOW_S
    assert b.recovery_time(nominal, nominal, dt) == 0.0
    worse = nominal.copy()
    worse[k0:] = 2e-3
    assert b.recovery_time(worse, nominal, dt) is None


def test_the_slalom_board_makes_a_long_route_along_its_lanes():
    from experiments.evaluation import build_graph

    m = b.slalom_board()
    assert len(m.geometry.holes) == 0 and len(m.course) == 18
    g = build_graph("course", m, 0.00635)
    path = g.plan(m.course[0], m.course[-1])
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    assert 2.3 < length < 3.0


@pytest.mark.slow
def test_a_small_run_writes_its_table_picture_and_records(tmp_path):
    code = b.main(["--layouts", "rooms/2x2-door1.2d", "--perturbations", "obs_delay_steps",
                   "--levels", "middle", "--controllers", "mpc", "--no-recovery",
                   "--no-model", "--no-course", "--out", str(tmp_path)])
    assert code == 0
    blob = json.loads((tmp_path / "results.json").read_text())
    rows = blob["robustness"]["all"]
    assert [r["perturbation"] for r in rows] == ["nominal", "obs_delay_steps"]
    assert rows[0]["success_rel"] == 1.0 and rows[1]["value"] == "2 steps"
    assert (tmp_path / "success_vs_level.png").stat().st_size > 10_000
    assert "obs_delay_steps" in (tmp_path / "robustness.txt").read_text()


def test_the_docs_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    assert blocks
    for block in blocks:
        exec(block, {})
