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
    one = next(v for v in found if v.segment and v.index == 1 and v.which == "clearance")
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


def _contains_in_order(path, points) -> bool:
    """Whether every row of ``points`` is a row of ``path``, in the same order."""
    at = 0
    for p in np.asarray(points):
        hits = np.flatnonzero(np.all(np.abs(path[at:] - p) < 1e-12, axis=1))
        if not len(hits):
            return False
        at += int(hits[0]) + 1
    return True


# an S through an open board: from the start the later waypoints are all in sight
S_COURSE = [(-0.04, -0.02), (-0.04, 0.02), (-0.012, 0.02), (-0.012, -0.02), (0.012, -0.02),
            (0.012, 0.02), (0.04, 0.02), (0.04, -0.02)]


def test_every_waypoint_is_passed_in_order_even_when_a_later_one_is_in_sight():
    m = Maze.from_geometry((0.1, 0.06), (), (), course=S_COURSE, name="s-course")
    g = planners.build("course", m, clearance=BALL)
    for shortcut in (False, True):
        path = g.plan(m.start_xy, m.goal_xy, shortcut=shortcut)
        assert _contains_in_order(path, S_COURSE), shortcut
        np.testing.assert_allclose(path, S_COURSE)  # nothing else: no skip, no shortcut
    # a start off the course joins at its first waypoint, though others are nearer
    off = np.array([0.0, 0.0])  # 12 mm from segments 2-4, outside `join` (10 mm here)
    g.join = 0.01
    path = g.plan(off, m.goal_xy)
    np.testing.assert_allclose(path[:2], [off, S_COURSE[0]])
    assert _contains_in_order(path, S_COURSE)
    # a start on the course (within `join`, e.g. after a replan) joins after its nearest point
    on = np.array([0.0, -0.016])  # 4 mm above segment 3
    path = g.plan(on, m.goal_xy)
    np.testing.assert_allclose(path, [on, *S_COURSE[4:]])
    near_start = np.array([-0.039, -0.018])  # on the first segment: the first waypoint
    np.testing.assert_allclose(g.plan(near_start, m.goal_xy)[:3], [near_start, *S_COURSE[:2]])
    # the goal is joined from the last waypoint only
    path = g.plan(m.start_xy, (0.0, 0.0))
    np.testing.assert_allclose(path[-2:], [S_COURSE[-1], (0.0, 0.0)])
    # saved and loaded, the graph plans the same way
    again = planners.WaypointGraph.from_dict(g.to_dict())
    np.testing.assert_allclose(again.plan(on, m.goal_xy), g.plan(on, m.goal_xy))


def test_a_course_through_a_wall_is_named_repaired_and_reported(caplog):
    walls = [(-0.0025, -0.03, 0.0025, 0.01)]
    course = [(-0.03, -0.02), (0.03, -0.02), (0.03, 0.02)]  # segment 0 runs through the wall
    m = Maze.from_geometry((0.1, 0.06), walls, (), course=course, name="through")
    with caplog.at_level("WARNING"):
        g = planners.build("course", m, clearance=BALL)
    assert "segment 0 (0 -> 1)" in caplog.text and "walls[0]" in caplog.text
    (rep,) = g.stats["repairs"]
    assert rep["segment"] == 0 and rep["obstacles"] == ["walls[0]"]
    way = np.array(rep["polyline"])
    np.testing.assert_allclose(way[[0, -1]], course[:2])
    assert len(way) >= 3 and rep["length_m"] > rep["straight_m"] == pytest.approx(0.06)
    path = g.plan(course[0], course[-1])
    assert _contains_in_order(path, course) and _contains_in_order(path, way)
    wall, _ = shapely_clearances(m, path)
    assert wall >= BALL - 1e-9
    with pytest.raises(ValueError, match=r"segment 0 \(0 -> 1\) comes .* of walls\[0\]"):
        planners.build("course", m, clearance=BALL, repair=False)


def test_a_start_or_goal_that_cannot_join_is_named():
    walls = [(-0.0025, -0.03, 0.0025, 0.03)]  # splits the board
    m = Maze.from_geometry((0.1, 0.06), walls, (), course=[(-0.03, 0.0), (-0.02, 0.0)],
                           name="split")
    g = planners.build("course", m, clearance=BALL)
    with pytest.raises(planners.NoPath, match="the goal .* cannot join the course"):
        g.plan((-0.03, 0.0), (0.03, 0.0))
    with pytest.raises(planners.NoPath, match="the start .* cannot join the course"):
        g.plan((0.03, 0.0), (-0.02, 0.0))


@pytest.mark.slow
def test_the_hard_boards_courses_are_plans_as_they_stand():
    from maze import suite

    for m in suite.layouts("hard"):
        cs = planners.CSpace(m)  # the board's own plan margins
        assert planners.check_course(cs) == [], m.name
        labels = cs.component(m.course)
        assert len(set(labels.tolist())) == 1 and labels[0] > 0, m.name  # one free region
