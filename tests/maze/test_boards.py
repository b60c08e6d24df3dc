"""The built-in wooden boards (wooden, wooden_easy, wooden_hard), checked with the exact engine."""

import cv2
import gymnasium as gym
import numpy as np
import pytest
import shapely

import maze  # noqa: F401  (registers the env ids)
from maze import Maze
from maze.measure import (
    BALL_DIAMETER,
    BALL_RADIUS,
    TIGHT,
    course_length,
    holes_near_turns,
    passages,
    polyline_distance,
    segment_widths,
    widths_along,
)
from maze.soundness import board_problems
from maze.suite import write_pictures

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
    assert {"wooden", "wooden_easy", "wooden_hard"} <= set(names)
    for name in ("wooden", "wooden_easy", "wooden_hard"):
        m = Maze.named(name)
        assert m.is_board and m.name == name
        assert m.size_m == pytest.approx((0.276, 0.231))


def _thickness(g) -> np.ndarray:
    return np.minimum(g.walls[:, 2] - g.walls[:, 0], g.walls[:, 3] - g.walls[:, 1])


@pytest.mark.parametrize("name", ["wooden", "wooden_easy", "wooden_hard"])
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


@pytest.mark.parametrize("name", ["wooden", "wooden_easy", "wooden_hard"])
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


def test_wooden_hard_is_as_hard_as_a_competition_board():
    m = Maze.named("wooden_hard")
    g = m.geometry
    assert 35 <= len(g.holes) <= 50
    turns = holes_near_turns(g, g.course)
    assert len(turns) >= 15 and all(t.turn_deg >= 90 and t.gap <= 0.005 for t in turns)
    tight = passages(g, g.course, *TIGHT)
    assert len(tight) >= 2 and all(0.0002 - 1e-9 <= p.room <= 0.0004 + 1e-9 for p in tight)
    w = segment_widths(g, g.course)
    corridor = w[w > TIGHT[1] + 1e-9]
    assert 1.3 * BALL_DIAMETER <= corridor.min() and corridor.max() <= 2.5 * BALL_DIAMETER
    assert 1.8 <= course_length(g.course) <= 2.2 and 60 <= len(g.course) <= 80
    # its own plan margins keep the course open, the tightest passage with 0.15 mm a side
    assert m.margin == pytest.approx(min(p.room for p in tight) - 1.5e-4, abs=1e-9)


def test_pictures_show_the_boards_with_their_course(tmp_path):
    files = write_pictures(tmp_path)
    assert [f.name for f in files] == ["wooden.png", "wooden_easy.png", "wooden_hard.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f.name for f in files)
    for f in files:
        img = cv2.imread(str(f))
        assert img is not None and img.shape[0] > 300 and img.shape[1] > 300
        # the course is drawn in purple (#6a3d9a) and the narrow passages in gold
        purple = (np.abs(img.astype(int) - (0x9a, 0x3d, 0x6a)).sum(axis=2) < 60).sum()
        assert purple > 200
    for f in (files[0], files[2]):  # wooden's and wooden_hard's passages are marked
        img = cv2.imread(str(f))
        gold = (np.abs(img.astype(int) - (0, 215, 255)).sum(axis=2) < 60).sum()
        assert gold > 30
    img = cv2.imread(str(files[2]))  # ... and wooden_hard's holes beyond the turns ringed red
    red = (np.abs(img.astype(int) - (0, 0, 255)).sum(axis=2) < 60).sum()
    assert red > 200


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
