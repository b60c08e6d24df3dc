"""Board measurements (maze/measure.py): widths, passages, turns, holes beyond turns, room."""

import math

import numpy as np
import pytest

from maze import Maze
from maze.geometry import Geometry
from maze.measure import (
    BALL_DIAMETER,
    BALL_RADIUS,
    TIGHT,
    course_length,
    course_room,
    holes_near_turns,
    passages,
    ray_distance,
    segment_clearances,
    segment_widths,
    turn_angles,
)
from maze.soundness import board_figures, board_problems


@pytest.fixture(scope="module")
def wooden():
    return Maze.named("wooden")


def test_widths_are_measured_exactly_across_a_gap():
    # A corridor along x, blocked by a cross wall with a 13.45 mm gap against the top frame, and
    # a second cross wall with a 20 mm gap between two walls.
    walls = [(-0.0400, -0.0500, -0.0355, 0.03655),   # gap above to the frame at y = 0.05
             (0.0300, -0.0500, 0.0345, -0.0100),     # lower part of the second cross wall
             (0.0300, 0.0100, 0.0345, 0.0500)]       # upper part: a 20 mm gap between them
    m = Maze.from_geometry((0.2, 0.1), walls, (), course=[(-0.09, 0.04327), (-0.02, 0.04327),
                                                          (0.0, 0.0), (0.09, 0.0)])
    g = m.geometry
    found = passages(g, g.course, 0.0132, 0.0137)
    assert len(found) == 1
    assert found[0].width == pytest.approx(0.01345, abs=1e-12)
    assert -0.0400 <= found[0].xy[0] <= -0.0355
    assert found[0].end - found[0].start == pytest.approx(0.0045, abs=5e-4)
    wide = passages(g, g.course, 0.019, 0.021)
    assert len(wide) == 1 and wide[0].width == pytest.approx(0.020, abs=1e-12)
    # rays: to a wall face, to the frame, from inside a wall
    p = np.array([[0.0, 0.02], [0.0, 0.0], [0.032, 0.0]])
    u = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    np.testing.assert_allclose(ray_distance(g, p, u), [0.03, 0.05, 0.01], atol=1e-12)
    diag = np.array([[math.sqrt(0.5), math.sqrt(0.5)]])
    np.testing.assert_allclose(ray_distance(g, [[0.0, 0.0]], diag), [0.03 * math.sqrt(2)],
                               atol=1e-12)
    assert ray_distance(g, [[-0.038, 0.0]], [[1.0, 0.0]])[0] == 0.0  # inside a wall


def test_board_problems_names_what_is_wrong():
    walls = [(-0.01, -0.05, 0.01, 0.0)]
    holes = [(0.05, 0.0, 0.0075), (-0.06, -0.005, 0.0072)]
    course = [(-0.08, 0.02), (0.08, 0.02)]
    m = Maze.from_geometry((0.2, 0.1), walls, holes, (-0.08, 0.02), (0.08, 0.02), course)
    assert board_problems(m) == []
    # the course crosses a hole's disc
    bad = Maze.from_geometry((0.2, 0.1), walls, [(0.05, 0.02, 0.0075)], (-0.08, 0.02),
                             (0.08, 0.02), course)
    assert any("course[0] -> course[1]: not clear" in p for p in board_problems(bad))
    # a hole far from the route
    far = Maze.from_geometry((0.2, 0.1), walls, [(-0.08, -0.04, 0.0075)], (-0.08, 0.02),
                             (0.08, 0.02), course)
    assert any("holes[0]" in p and "from the course" in p for p in board_problems(far))
    # a course through a wall, and a goal that is not the course's end
    blocked = Maze.from_geometry((0.2, 0.1), [(-0.01, -0.05, 0.01, 0.05)], (), (-0.08, 0.02),
                                 (0.07, 0.0), course)
    problems = board_problems(blocked)
    assert any("not clear" in p for p in problems)
    assert any("goal is not the course's last" in p for p in problems)
    assert any("different free regions" in p for p in problems)


def test_figures_summarise_the_board(wooden):
    f = board_figures(wooden)
    g = wooden.geometry
    assert f["holes"] == len(g.holes) and f["waypoints"] == len(g.course)
    assert f["course_m"] == pytest.approx(course_length(g.course), abs=1e-4)
    assert f["narrow_passages_mm"] == [round(p.width * 1000, 3) for p in passages(g, g.course)]
    assert 4.0 <= f["wall_thickness_mm"][0] <= f["wall_thickness_mm"][1] <= 5.0



def test_the_suite_still_exports_the_measurements():
    from maze import measure, soundness, suite

    for name in ("passages", "widths_along", "ray_distance", "course_length", "Passage",
                 "NARROW"):
        assert getattr(suite, name) is getattr(measure, name)
    for name in ("board_problems", "board_figures", "same_region", "placed"):
        assert getattr(suite, name) is getattr(soundness, name)


def _corridor_board():
    """A 20 mm corridor along y = 0 with a gate at x = 0 leaving 13.3 mm (0.3 mm a side), a
    90-degree turn up at x = 0.075 into an open column, and holes: one just beyond the turn,
    one on its inside, one beyond but too far."""
    walls = [(-0.1, -0.05, 0.1, -0.01),           # below the corridor
             (-0.1, 0.01, 0.05, 0.05),            # above it, up to the open column
             (-0.00225, -0.01, 0.00225, -0.00665),   # the gate's two stubs
             (-0.00225, 0.00665, 0.00225, 0.01)]
    r = 0.0072
    far = 0.0066 * math.sqrt(0.5)
    holes = [(0.075 + 0.0035 + r, 0.0, r),        # 3.5 mm straight on beyond the corner
             (0.075 - 0.004 - r, 0.03, r),        # inside the turn (left of the way up)
             (0.075 + far, -far, 0.0001)]         # a tiny one 6.5 mm beyond, on the bisector
    course = [(-0.09, 0.0), (0.0, 0.0), (0.075, 0.0), (0.075, 0.035)]
    return Geometry((0.2, 0.1), walls, holes, course=course)


def test_passages_report_the_room_a_side_and_the_segment():
    g = _corridor_board()
    found = passages(g, g.course, *TIGHT)
    assert len(found) == 1  # one stretch, though segments 0 and 1 both cross the gate
    p = found[0]
    assert p.width == pytest.approx(0.0133, abs=1e-12)
    assert p.room == pytest.approx(0.0003, abs=1e-12) and p.segment == 0
    assert p.end - p.start == pytest.approx(0.0045, abs=5e-4)
    w = segment_widths(g, g.course)
    assert w[0] == pytest.approx(0.0133, abs=1e-12) and w[1] == pytest.approx(0.0133, abs=1e-12)
    assert w[2] == pytest.approx(0.05, abs=1e-12)  # the open column: 25 mm either side


def test_turn_angles():
    c = [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (1.5, 1.5)]
    np.testing.assert_allclose(turn_angles(c), [0, 0, 90, 90, 180 - 45, 0], atol=1e-9)


def test_holes_near_turns_count_only_the_outer_side_within_reach():
    g = _corridor_board()
    found = holes_near_turns(g, g.course)
    assert [t.hole for t in found] == [0]  # not the inner one, not the one 6.5 mm away
    t = found[0]
    assert t.waypoint == 2 and t.turn_deg == pytest.approx(90)
    assert t.gap == pytest.approx(0.0035, abs=1e-9) and t.angle_deg == pytest.approx(0.0)
    wide = holes_near_turns(g, g.course, reach=0.007)
    assert [x.hole for x in wide] == [0, 2] and wide[1].angle_deg == pytest.approx(45.0)
    assert holes_near_turns(g, g.course, min_turn=120) == []


def test_segment_clearances_are_exact_and_name_the_obstacle():
    g = _corridor_board()
    wall, hole, wi, hi = segment_clearances(g, g.course[:-1], g.course[1:])
    np.testing.assert_allclose(wall, [0.00665, 0.00665, 0.01], atol=1e-12)
    assert set(wi[:2].tolist()) <= {2, 3} and wi[2] == 0
    np.testing.assert_allclose(hole[1:], [0.0035, 0.0035], atol=1e-12)
    assert hi[1:].tolist() == [0, 0]
    # through a wall: 0, and the wall named; the frame is -1
    wall, _, wi, _ = segment_clearances(g, [[0.0, -0.03], [-0.095, 0.0]], [[0.0, -0.02],
                                                                          [-0.095, 0.001]])
    assert wall[0] == 0.0 and wi[0] == 0
    assert wall[1] == pytest.approx(0.005, abs=1e-12) and wi[1] == -1
    room = course_room(g)
    assert room.tightest() == 0 and room.blocked().tolist() == []
    assert room.tightest_hole() in (1, 2)


def test_figures_of_a_hard_board_count_what_makes_it_hard():
    m = Maze.named("wooden_hard")
    f = board_figures(m)
    g = m.geometry
    assert f["holes_near_turns"] == len(holes_near_turns(g, g.course)) >= 15
    assert f["tight_passages"] == len(passages(g, g.course, *TIGHT)) >= 2
    assert all(0.2 <= r <= 0.4 for r in f["tight_room_mm"])
    lo, hi = f["corridor_d"]
    assert 1.3 <= lo <= hi <= 2.5
    assert f["course_m"] == pytest.approx(course_length(g.course), abs=1e-4)
    assert f["margin_mm"] == pytest.approx(m.margin * 1000)
    assert board_problems(m) == []
    assert math.isclose(BALL_DIAMETER, 2 * BALL_RADIUS)
    # rays along the course's normal at the first waypoint reach the walls of its corridor
    p, n = g.course[:1], np.array([[0.0, 1.0]])
    assert ray_distance(g, p, n)[0] + ray_distance(g, p, -n)[0] >= 1.3 * BALL_DIAMETER
