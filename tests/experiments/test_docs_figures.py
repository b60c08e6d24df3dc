"""experiments/docs_figures.py: every picture the handbook shows has a producer."""

from __future__ import annotations

import fnmatch
import re
from pathlib import Path

import numpy as np

from experiments import docs_figures

ROOT = Path(__file__).resolve().parents[2]


def test_every_picture_of_the_docs_and_the_readme_has_a_producer():
    shown = set()
    for page in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        base = "docs/" if page.name == "README.md" else ""
        for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text(encoding="utf-8")):
            shown.add(link[len(base):] if base and link.startswith(base) else link)
    patterns = [p for outs in docs_figures.OUTPUTS.values() for p in outs]
    orphans = sorted(s for s in shown if not any(fnmatch.fnmatch(s, p) for p in patterns))
    assert not orphans, f"pictures no command makes: {orphans}"
    assert set(docs_figures.OUTPUTS) == set(docs_figures.FIGURES)


def test_the_training_curves_are_drawn_from_the_shipped_records(tmp_path):
    written = docs_figures.learning_png(tmp_path)
    assert [p.name for p in written] == ["ddpg_local_success.png", "ddpg_local_vel_success.png",
                                         "ddpg_track_success.png"]
    assert all(p.stat().st_size > 5000 for p in written)


def test_unknown_figures_are_refused_by_name(capsys):
    import pytest

    with pytest.raises(SystemExit):
        docs_figures.main(["--only", "nosuch"])
    assert "nosuch" in capsys.readouterr().err


def test_the_worst_turn_is_the_sharp_one_beside_a_hole():
    from maze import Maze

    course = [(-0.1, -0.05), (-0.05, -0.04), (0.05, -0.04), (0.05, 0.05)]  # a slight, a 90 deg
    m = Maze.from_geometry(size=(0.25, 0.15), holes=[(0.07, -0.06, 0.0075), (-0.05, 0.03, 0.0075)],
                           course=course)
    centre, turn = docs_figures.worst_turn(m)
    np.testing.assert_allclose(centre, (0.05, -0.04))
    assert 85 < turn < 95
