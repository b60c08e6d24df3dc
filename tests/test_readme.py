"""The README's and the docs pages' examples run as printed; every Python block parses."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = sorted((ROOT / "docs").glob("*.md"))


def _blocks(lang: str, files=None) -> list[str]:
    files = [README, *PAGES] if files is None else files
    return [b for f in files for b in re.findall(rf"```{lang}\n(.*?)```",
                                                 f.read_text(encoding="utf-8"), flags=re.S)]


@pytest.mark.parametrize("page", [README, *PAGES], ids=lambda p: p.name)
def test_every_python_block_parses(page):
    for block in _blocks("python", [page]):
        ast.parse(block)  # a SyntaxError names the page's broken example


def test_readme_is_a_front_door():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    first_screen = "\n".join(text.splitlines()[:30])
    for must in ("make run", "make test", "source .venv/bin/activate"):
        assert must in text
    assert "make run" in first_screen
    for page in re.findall(r"\]\((docs/[^)#]+)", text):  # every linked page exists
        assert (ROOT / page).exists(), page


def test_board_file_example_loads():
    from maze import Maze

    (text,) = [b for b in _blocks("yaml") if "size:" in b and "walls:" in b]
    m = Maze.from_yaml(text, source="docs")
    assert m.is_board and m.size_m == (0.276, 0.231)
    assert len(m.geometry.walls) >= 2 and len(m.geometry.holes) >= 1
    assert m.course is not None and np.allclose(m.course[0], m.start_xy)


def test_from_geometry_example_builds():
    from maze import Maze

    (block,) = [b for b in _blocks("python") if "Maze.from_geometry(" in b
                and 'name="my-board")' in b]
    call = block[block.index("m = Maze.from_geometry("):block.index('name="my-board")') + 16]
    scope: dict = {"Maze": Maze}
    exec(call, scope)
    m = scope["m"]
    assert m.name == "my-board" and len(m.geometry.holes) == 1


def test_plan_follower_example_reaches_the_goal(capsys):
    (block,) = [b for b in _blocks("python", [README]) if "while not (terminated or truncated)"
                in b and "PlanFollower(" in b]
    scope: dict = {}
    exec(block, scope)
    assert scope["info"]["is_success"]
    assert scope["info"]["steps"] < 3000
    assert capsys.readouterr().out.startswith("True ")


def test_evaluation_example_scores_with_an_interval(capsys):
    (block,) = [b for b in _blocks("python", [README]) if "evaluate(" in b]
    scope: dict = {}
    exec(block, scope)
    res = scope["result"]
    assert res.summary["episodes"] == 3 * len({r["layout"] for r in res.records})
    assert "%" in capsys.readouterr().out


@pytest.mark.skipif(shutil.which("mkdocs", path=str(Path(sys.executable).parent)) is None,
                    reason="mkdocs is not installed (pip install -e .[dev])")
def test_the_docs_site_builds_without_warnings(tmp_path):
    exe = Path(sys.executable).parent / "mkdocs"
    out = subprocess.run([str(exe), "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
