"""Shared layouts and hypothesis strategies for the planner tests."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import strategies as st

from maze import Maze, generate

KINDS = ("backtracker", "braid", "rooms")

# A generated layout: kind, odd size (corridors line up with the outer walls) and seed.
layouts = st.builds(
    lambda kind, size, seed: generate(kind, size, size, seed=seed),
    st.sampled_from(KINDS), st.sampled_from([9, 11, 13]), st.integers(0, 10_000),
)

TWO_ROOMS = """\
#########
#S..#...#
#...#...#
#...#..G#
#########
"""


@pytest.fixture
def two_rooms() -> Maze:
    """Two boxes with no door between them."""
    return Maze.from_ascii(TWO_ROOMS, name="two_rooms")


def random_free_points(cspace, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 2)`` world points on free pixels (pixel centres)."""
    free = np.argwhere(cspace.free_px)
    return cspace.px_centre(free[rng.integers(len(free), size=n)])


BALL = 0.00635  # m: the steel ball's radius (the wall clearance of the narrow-passage boards)
SLACK = 0.0003  # m: what a narrow passage leaves the ball centre on each side


def walls_passage(width_extra: float = 2 * SLACK) -> Maze:
    """A board split by a 5 mm wall whose only opening is ``2 BALL + width_extra`` wide: with
    clearance ``BALL`` the ball centre has ``width_extra`` to spare there."""
    gap = 2 * BALL + width_extra
    walls = [(-0.0025, -0.03, 0.0025, -gap / 2), (-0.0025, gap / 2, 0.0025, 0.03)]
    return Maze.from_geometry((0.08, 0.06), walls, start=(-0.03, 0.0), goal=(0.03, 0.0),
                              name="walls-passage")


def hole_passage(hole_clearance: float = 0.001) -> Maze:
    """A board split by a wall that stops 2 BALL + ... short of a round hole: the only route
    passes between the wall's end and the hole, leaving the ball centre ``2 SLACK``."""
    r, top = 0.007, 0.005
    y = top + BALL + hole_clearance + 2 * SLACK + r  # the hole's centre above the wall's end
    hh = y + r + 0.003  # the frame is 3 mm above the hole: no way round it
    walls = [(-0.0025, -hh, 0.0025, top)]
    holes = [(0.0, y, r)]
    return Maze.from_geometry((0.08, 2 * hh), walls, holes, start=(-0.03, -0.01),
                              goal=(0.03, -0.01), name="hole-passage")


def shapely_clearances(maze: Maze, path: np.ndarray) -> tuple[float, float]:
    """The least distance of a path's segments to walls (and the frame) and to the holes'
    edges, measured with shapely on the layout's own rectangles and discs (an oracle apart
    from the planners' engine)."""
    import shapely

    g = maze.geometry
    line = shapely.LineString(path)
    hw, hh = g.half
    frame = shapely.box(-hw, -hh, hw, hh).exterior
    wall = min([shapely.distance(line, frame)]
               + [shapely.distance(line, shapely.box(*w)) for w in g.walls])
    hole = min([shapely.distance(line, shapely.Point(x, y)) - r for x, y, r in g.holes]
               + [shapely.distance(line, shapely.box(*p)) for p in g.pits] + [np.inf])
    return float(wall), float(hole)
