"""The README's examples run as printed."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_board_file_example_loads():
    from maze import Maze

    (text,) = [b for b in _blocks("yaml") if "size:" in b and "walls:" in b]
    m = Maze.from_yaml(text, source="README.md")
    assert m.is_board and m.size_m == (0.276, 0.231)
    assert len(m.geometry.walls) == 2 and len(m.geometry.holes) == 1
    assert m.course is not None and np.allclose(m.course[0], m.start_xy)


def test_from_geometry_example_builds():
    from maze import Maze

    (block,) = [b for b in _blocks("python") if "Maze.from_geometry(" in b]
    call = block[block.index("m = Maze.from_geometry("):block.index('name="my-board")') + 16]
    scope: dict = {"Maze": Maze}
    exec(call, scope)
    m = scope["m"]
    assert m.name == "my-board" and len(m.geometry.holes) == 1


def test_plan_follower_example_reaches_the_goal(capsys):
    (block,) = [b for b in _blocks("python") if "while not (terminated or truncated)" in b
                and "PlanFollower(" in b]
    scope: dict = {}
    exec(block, scope)
    assert scope["info"]["is_success"]
    assert scope["info"]["steps"] < 3000
    assert capsys.readouterr().out.startswith("True ")
