"""The built-in wooden boards, checked with the exact engine, and the board measurements."""

import math

import cv2
import gymnasium as gym
import numpy as np
import pytest
import shapely

import maze  # noqa: F401  (registers the env ids)
from maze import Maze
from maze.generate import polyline_distance
from maze.suite import (
    BALL_DIAMETER,
    BALL_RADIUS,
    board_figures,
    board_problems,
    course_length,
    passages,
    ray_distance,
    widths_along,
    write_pictures,
)

R = BALL_RADIUS
WALL_CLEARANCE = R + 1e-4  # the course keeps the ball radius + 0.1 mm from walls
HOLE_CLEARANCE = 5e-4  # ... and 0.5 mm outside every hole


@pytest.fixture(scope="module")
def wooden():
    return Maze.named("wooden")


@pytest.fixture(scope="module")
def easy():
    return Maze.named("wooden_easy")


def test_the_boards_are_built_in():
    names = Maze.names()
    assert "wooden" in names and "wooden_easy" in names
    for name in ("wooden", "wooden_easy"):
        m = Maze.named(name)
        assert m.is_board and m.name == name
        assert m.size_m == pytest.approx((0.276, 0.231))


def _thickness(g) -> np.ndarray:
    return np.minimum(g.walls[:, 2] - g.walls[:, 0], g.walls[:, 3] - g.walls[:, 1])


@pytest.mark.parametrize("name", ["wooden", "wooden_easy"])
def test_course_fits_the_ball_and_keeps_its_clearances(name):
    m = Maze.named(name)
    g = m.geometry
    c = g.course
    assert g.fits(c, WALL_CLEARANCE, 0.0).all()
    assert g.segment_clear(c[:-1], c[1:], WALL_CLEARANCE, HOLE_CLEARANCE).all()
    np.testing.assert_allclose(m.start_xy, c[0])
    np.testing.assert_allclose(m.goal_xy, c[-1])
    # one free region holds start, goal and the whole course (shapely's measure of the route)
    regions = g.regions(WALL_CLEARANCE, 0.0)
    home = [r for r in regions if r.covers(shapely.Point(*c[0]))]
    assert len(home) == 1
    assert home[0].covers(shapely.Point(*c[-1]))
    assert home[0].covers(shapely.LineString(c))
    assert board_problems(m) == []


@pytest.mark.parametrize("name", ["wooden", "wooden_easy"])
def test_holes_lie_beside_the_route_and_walls_are_real(name):
    g = Maze.named(name).geometry
    d = polyline_distance(g.holes[:, :2], g.course)
    assert (d <= 0.030).all()  # beside the route ...
    assert (d >= g.holes[:, 2] + HOLE_CLEARANCE - 1e-12).all()  # ... never across it
    assert ((g.holes[:, 2] >= 0.007) & (g.holes[:, 2] <= 0.0075)).all()
    assert (g.wall_distance(g.holes[:, :2], edge=False) >= g.holes[:, 2]).all()  # no overlap
    t = _thickness(g)
    assert t.min() >= 0.004 - 1e-9 and t.max() <= 0.005 + 1e-9
    assert g.size == pytest.approx((0.276, 0.231))


def test_wooden_figures(wooden):
    g = wooden.geometry
    assert 30 <= len(g.holes) <= 60
    assert len(g.course) >= 30
    assert 1.4 <= course_length(g.course) <= 1.6
    found = passages(g, g.course, 0.0132, 0.0137)
    assert len(found) >= 2
    for p in found:
        assert 0.0132 <= p.width <= 0.0137
        # a passage is a real gap: walls (or the frame) within its width on both sides
        assert g.wall_distance(np.array(p.xy)) <= p.width / 2 + 1e-9
    # nowhere along the course is the ball squeezed more than in the passages
    _, _, w = widths_along(g, g.course)
    assert w.min() >= 0.0132 - 1e-9


def test_wooden_easy_is_the_stepping_stone(wooden, easy):
    g, hard = easy.geometry, wooden.geometry
    _, _, w = widths_along(g, g.course)
    assert w.min() >= BALL_DIAMETER + 0.002  # at least 2 mm of slack everywhere
    assert passages(g, g.course, 0.0, BALL_DIAMETER + 0.002) == []
    assert 10 <= len(g.holes) < len(hard.holes)
    assert 0.8 <= course_length(g.course) <= 1.2 < course_length(hard.course)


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


def test_pictures_show_the_boards_with_their_course(tmp_path):
    files = write_pictures(tmp_path)
    assert [f.name for f in files] == ["wooden.png", "wooden_easy.png"]
    for f in files:
        img = cv2.imread(str(f))
        assert img is not None and img.shape[0] > 300 and img.shape[1] > 300
        # the course is drawn in purple (#6a3d9a) and the narrow passages in gold
        purple = (np.abs(img.astype(int) - (0x9a, 0x3d, 0x6a)).sum(axis=2) < 60).sum()
        assert purple > 200
    img = cv2.imread(str(files[0]))  # wooden's narrow passages are marked
    gold = (np.abs(img.astype(int) - (0, 215, 255)).sum(axis=2) < 60).sum()
    assert gold > 30


def test_figures_summarise_the_board(wooden):
    f = board_figures(wooden)
    g = wooden.geometry
    assert f["holes"] == len(g.holes) and f["waypoints"] == len(g.course)
    assert f["course_m"] == pytest.approx(course_length(g.course), abs=1e-4)
    assert f["narrow_passages_mm"] == [round(p.width * 1000, 3) for p in passages(g, g.course)]
    assert 4.0 <= f["wall_thickness_mm"][0] <= f["wall_thickness_mm"][1] <= 5.0


def test_ball_never_leaves_the_free_space_on_the_wooden_board():
    env = gym.make("Labyrinth-v0", maze="wooden")
    try:
        board = env.unwrapped.board
        g = env.unwrapped.maze.geometry
        rng = np.random.default_rng(0)
        starts = g.sample_fits(rng, 40, R + 2e-4, 1e-3)
        closest, steps, captured = np.inf, 0, 0
        for k, start in enumerate(starts):
            env.reset(seed=k, options={"start": start})
            action = rng.choice([-1.0, 1.0], 2)
            for t in range(300):
                if t % 15 == 0:  # bang-bang: full tilts held for 150 ms
                    action = rng.choice([-1.0, 1.0], 2)
                _, _, terminated, truncated, info = env.step(action)
                steps += 1
                xy = np.asarray(board.ball_position()[:2], dtype=float)
                assert not info["fell"]
                if info["hole"]:
                    captured += 1
                    assert int(g.hole_at(xy)) >= 0 or g.hole_distance(xy) < 1e-3
                    break
                assert g.contains(xy)
                closest = min(closest, float(g.wall_distance(xy)))
                if terminated or truncated:
                    break
        # contacts may press the ball a fraction of a millimetre into a wall, never through it
        assert closest >= R - 1e-3
        assert steps > 1000 and captured >= 10  # the ball rolled, and holes caught it
    finally:
        env.close()
