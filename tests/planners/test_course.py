from pathlib import Path

import numpy as np
import pytest

import planners
from maze import Maze

from .conftest import BALL, shapely_clearances

BOARD = Path(__file__).parent / "data" / "practice.yaml"


def board_with_course(course):
    walls = [(-0.0025, -0.03, 0.0025, 0.01)]
    holes = [(0.025, -0.015, 0.007)]
    return Maze.from_geometry((0.1, 0.06), walls, holes, course=course, name="coursed")


def test_good_course_is_the_plan():
    course = [(-0.03, -0.02), (-0.025, 0.02), (0.025, 0.02), (0.03, 0.005)]
    m = board_with_course(course)
    g = planners.build("course", m, clearance=BALL)
    assert g.stats["violations"] == []
    np.testing.assert_allclose(g.nodes, course)
    path = g.plan(course[0], course[-1])
    np.testing.assert_allclose(path, course)


def test_bad_segments_are_named_and_never_planned():
    # segment 1 grazes the wall's top, segment 2 runs over the hole
    course = [(-0.03, 0.02), (-0.01, 0.014), (0.01, 0.014), (0.025, -0.012), (0.04, -0.02)]
    m = board_with_course(course)
    cs = planners.CSpace(m, BALL)
    found = planners.check_course(cs)
    kinds = {(v.index, v.which) for v in found}
    assert (1, "clearance") in kinds and (2, "hole_clearance") in kinds
    assert all(v.by > 0 for v in found)
    one = next(v for v in found if v.index == 1 and v.which == "clearance")
    # the segment at y = 14 mm keeps 4 mm from the wall's top at 10 mm: 2.35 mm short
    assert one.by == pytest.approx(BALL - 0.004, abs=1e-6)
    assert "segment 1" in str(one) and "mm" in str(one)
    g = planners.build("course", m, clearance=BALL)
    assert len(g.stats["violations"]) == len(found)
    path = g.plan(course[0], course[-1])
    wall, hole = shapely_clearances(m, path)
    assert wall >= BALL - 1e-5 and hole >= cs.hole_clearance - 1e-5
    with pytest.raises(ValueError, match="segment 1 .*clearance"):
        planners.build("course", m, clearance=BALL, strict=True)


def test_layout_without_a_course_is_refused():
    with pytest.raises(ValueError, match="has no course"):
        planners.build("course", Maze.named("classic"))


def test_practice_board_course():
    m = Maze.from_file(BOARD)
    g = planners.build("course", m, clearance=BALL)
    path = g.plan(m.course[0], m.course[-1])
    wall, hole = shapely_clearances(m, path)
    assert wall >= BALL - 1e-5 and hole >= 0.001 - 1e-5
