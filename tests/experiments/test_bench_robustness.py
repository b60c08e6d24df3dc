"""The robustness table (experiments/bench_robustness.py): no bad input kills the process or
passes silently, and every error names its problem.

The whole table runs once, in a subprocess of its own (which forks a process per case, two at a
time), and each case is a test here. The fault and concurrency cases run real entry points, so
the table takes a minute or two.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.bench_robustness import CATEGORIES, cases

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1200)]  # (a busy machine: minutes)
REPO = Path(__file__).resolve().parents[2]
TABLE = cases()


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[str, dict]:
    out = tmp_path_factory.mktemp("robustness") / "outcomes.json"
    proc = subprocess.run([sys.executable, "-m", "experiments.bench", "robustness", "--json",
                           str(out)], cwd=REPO, capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    rows = json.loads(out.read_text())
    assert "overall" in proc.stdout and "PASS cases >= 170" in proc.stdout
    return {r["name"]: r for r in rows}


def test_the_table_covers_every_category_with_enough_cases():
    assert len(TABLE) >= 170
    assert {c.category for c in TABLE} == set(CATEGORIES)
    assert len({c.name for c in TABLE}) == len(TABLE)  # names identify the cases
    per_category = {cat: sum(c.category == cat for c in TABLE) for cat in CATEGORIES}
    assert min(per_category.values()) >= 5, per_category


@pytest.mark.parametrize("case", [pytest.param(c, id=c.name) for c in TABLE])
def test_case_neither_kills_nor_passes_silently_and_names_its_problem(outcomes, case):
    got = outcomes[case.name]
    assert got["kind"] != "kill", got["detail"]
    assert got["kind"] != "silent", got["detail"]
    assert got["ok"], got["detail"]
