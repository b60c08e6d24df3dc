"""Physics on metric boards: rolling, walls from rectangles, the round-hole rule, narrow gaps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maze import Maze
from maze.board import Board
from maze.stress import bang_bang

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


def test_rolling_acceleration_on_a_metric_board(board_maze):
    with Board(board_maze, actuator="direct") as b:
        b.reset((-0.03, 0.0), tilt=(5 * DEG, 0.0))
        xs = np.array([(b.step(), b.ball_position())[1] for _ in range(30)])
    t = np.arange(1, 31) * 0.01
    accel = 2.0 * np.polyfit(t[5:], xs[5:, 0], 2)[0]
    assert accel == pytest.approx(5.0 / 7.0 * G * math.sin(5 * DEG), rel=0.05)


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


def test_no_escape_under_bang_bang_on_a_metric_board(board_maze):
    with Board(board_maze) as b:
        res = bang_bang(b, np.random.default_rng(11), episodes=1000, steps=120)
    assert res.episodes == 1000
    assert res.escapes == 0, res.first_escape
    assert res.max_penetration < 0.002  # impacts at up to ~0.8 m/s sink the ball < 2 mm
    assert res.max_speed > 0.3  # the policy really throws the ball about
    assert res.holes > 0  # and some episodes end in a hole


def test_rejects_an_unbuildable_board():
    with pytest.raises(ValueError, match="maze must be a maze.Maze"):
        Board("classic")
