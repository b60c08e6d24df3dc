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
