"""Physics on metric boards: rolling, walls from rectangles, the round-hole rule, narrow gaps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maze import Maze
from maze.board import Board
from maze.stress import bang_bang, walls_only

G = 9.81
DEG = math.pi / 180.0
R = 0.00635


def _board_with_holes() -> Maze:
    """A 0.276 x 0.231 m board: strips 4.5 mm thick, a gap 0.6 mm wider than the ball, holes."""
    gap = 2 * R + 0.0006
    walls = [
        (-0.138, 0.03, -0.02, 0.0345),                 # a long strip from the left frame
        (-0.02 + gap, 0.03, 0.138, 0.0345),            # its other half: the narrow gap between
        (0.05, -0.1155, 0.0545, -0.03),                # a strip up from the bottom frame
        (-0.09, -0.07, -0.0855, 0.0),                  # a free-standing post
    ]
    holes = [(0.0, -0.05, 0.0072), (0.09, 0.08, 0.0075), (-0.11, 0.08, 0.0072),
             (0.1, -0.08, 0.007)]
    return Maze.from_geometry((0.276, 0.231), walls, holes, start=(-0.11, -0.09),
                              goal=(0.11, 0.1), name="test-board")


@pytest.fixture(scope="module")
def board_maze() -> Maze:
    return _board_with_holes()


@pytest.fixture(scope="module")
def wooden() -> Maze:
    return Maze.named("wooden")


def _free_run(m: Maze, length: float) -> np.ndarray:
    """A start from which the ball can roll ``length`` metres towards +x without meeting a wall
    or a hole (exact segment check), on the course of ``m``."""
    g, r = m.geometry, R
    for p in m.course:
        if g.segment_clear(p, p + (length, 0.0), r + 1e-3, r + 1e-3):
            return p
    raise AssertionError("no free straight run on the course")


@pytest.mark.parametrize("deg", [2.0, 5.0])
def test_rolling_acceleration_on_the_wooden_board(wooden, deg):
    start = _free_run(wooden, 0.05)
    with Board(wooden, actuator="direct") as b:
        b.reset(start, tilt=(deg * DEG, 0.0))
        xs = np.array([(b.step(), b.ball_position())[1] for _ in range(30)])
    t = np.arange(1, 31) * 0.01
    accel = 2.0 * np.polyfit(t[5:], xs[5:, 0], 2)[0]
    assert accel == pytest.approx(5.0 / 7.0 * G * math.sin(deg * DEG), rel=0.05)
    assert np.abs(xs[:, 1] - start[1]).max() < 1e-6


@pytest.mark.parametrize(("offset", "falls"), [(0.0, True), (0.0072 + 0.001, False),
                                               (-(0.0072 + 0.001), False), (0.0072 - 0.001, True)])
def test_round_hole_rule(board_maze, offset, falls):
    """A ball rolled across a hole's middle falls in; one passing 1 mm outside its disc does
    not; one passing 1 mm inside the rim does."""
    hx, hy, hr = board_maze.geometry.holes[0]
    with Board(board_maze, actuator="direct") as b:
        b.reset((hx - 0.03, hy + offset), tilt=(3 * DEG, 0.0))
        seen = []
        for _ in range(120):
            ev = b.step()
            seen.append((ev.in_hole, b.ball_position().copy()))
            if ev.in_hole:
                break
        dropped = seen[-1][0]
        assert dropped == falls
        if falls:
            # Captured at the first step whose centre is inside the disc, not before.
            before = seen[-2][1]
            assert np.hypot(before[0] - hx, before[1] - hy) >= hr
            np.testing.assert_allclose(b.ball_position(), (hx, hy), atol=1e-9)
        else:
            assert seen[-1][1][0] > hx + hr  # it rolled past the hole


def test_ball_threads_a_gap_barely_wider_than_it(board_maze):
    """The 13.3 mm gap in the strip at y = 30-34.5 mm lets the 12.7 mm ball through."""
    gap_x = -0.02 + (2 * R + 0.0006) / 2
    with Board(board_maze, actuator="direct") as b:
        b.reset((gap_x, 0.0), tilt=(0.0, 4 * DEG))
        for _ in range(120):
            b.step()
        assert b.ball_position()[1] > 0.0345 + R  # through, on the far side
        assert abs(b.ball_position()[0] - gap_x) < 0.0004


@pytest.mark.slow
def test_no_escape_under_bang_bang_on_the_wooden_board(wooden):
    """1000 episodes of full tilts against the wooden board's walls (its holes filled, so that
    the ball meets walls all episode long) never put the ball into or through a wall."""
    with Board(walls_only(wooden)) as b:
        res = bang_bang(b, np.random.default_rng(11), episodes=1000, steps=120)
    assert res.episodes == 1000 and res.steps == 120_000
    assert res.escapes == 0, res.first_escape
    assert res.max_penetration < 0.002  # impacts at up to ~0.6 m/s sink the ball < 2 mm
    assert res.max_speed > 0.3  # the policy really throws the ball about
    with Board(wooden) as b:
        res = bang_bang(b, np.random.default_rng(12), episodes=100, steps=120)
    assert res.escapes == 0 and res.holes > 50  # with its holes, most episodes end in one


def test_rejects_an_unbuildable_board():
    with pytest.raises(ValueError, match="maze must be a maze.Maze"):
        Board("classic")
