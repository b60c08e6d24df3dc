"""Procedural layouts: wall thickness, carving and drawing apart, large grids, metric boards."""

import hashlib

import numpy as np
import pytest
from scipy import ndimage

from maze import LayoutError, generate
from maze.generate import board, carve, hard_board, lattice_maze, polyline_distance, rasterise
from maze.geometry import STEEL_BALL_RADIUS
from maze.measure import (
    BALL_DIAMETER,
    TIGHT,
    course_length,
    holes_near_turns,
    passages,
    segment_widths,
)
from maze.soundness import board_problems

# sha256 (first 16 hex digits) of the wall grids, start and goal as generate() made them before
# walls could be thicker than one cell: wall=1 must keep every layout cell for cell.
PINNED = [
    ("backtracker", 21, 21, 1, 0, "9884f1e88363c88f", (1, 1), (19, 19)),
    ("backtracker", 30, 17, 2, 5, "05a25d7e27d743bd", (1, 1), (26, 14)),
    ("braid", 25, 25, 1, 3, "a1746e623b6b1331", (1, 1), (23, 23)),
    ("braid", 40, 33, 3, 11, "378f3a52db7856b2", (1, 1), (35, 31)),
    ("rooms", 15, 15, 1, 0, "017742ff523b2b33", (1, 1), (13, 13)),
    ("rooms", 31, 26, 2, 7, "2aea6c4b44df0a6d", (1, 1), (29, 23)),
    ("backtracker", 150, 150, 1, 1, "97046d14250b691f", (1, 1), (147, 147)),
    ("rooms", 101, 101, 1, 2, "9b990286329be52f", (1, 1), (99, 99)),
]


@pytest.mark.parametrize("kind, rows, cols, width, seed, digest, start, goal", PINNED)
def test_one_cell_walls_keep_the_layouts_unchanged(kind, rows, cols, width, seed, digest, start,
                                                    goal):
    for m in (generate(kind, rows, cols, seed=seed, width=width),
              generate(kind, rows, cols, seed=seed, width=width, wall=1)):
        assert hashlib.sha256(m.walls.tobytes()).hexdigest()[:16] == digest
        assert (m.start, m.goal) == (start, goal)
        assert m.name == f"{kind}-{rows}x{cols}-s{seed}" and m.meta == {"generator": kind}


def _thick(walls: np.ndarray, k: int) -> bool:
    """Every wall cell lies in a k x k block of wall cells (walls at least k cells thick)."""
    padded = np.pad(walls, k, constant_values=True)
    opened = ndimage.binary_opening(padded, structure=np.ones((k, k), bool))
    return bool(np.array_equal(opened[k:-k, k:-k], walls))


@pytest.mark.parametrize("kind", ["backtracker", "braid", "rooms"])
@pytest.mark.parametrize("width, wall", [(1, 2), (3, 4), (15, 4), (5, 1)])
def test_thick_walls_and_wide_corridors(kind, width, wall):
    n = 5
    size = wall + n * (width + wall)
    m = generate(kind, size, size, seed=4, width=width, wall=wall)
    assert m.shape == (size, size)
    assert m.walls[:wall].all() and m.walls[-wall:].all()
    assert m.walls[:, :wall].all() and m.walls[:, -wall:].all()
    assert _thick(m.walls, wall)
    assert not _thick(m.walls, wall + 1)  # exactly `wall` thick somewhere
    # a corridor is exactly `width` cells: the free square of the start corner, then wall
    assert m.free[wall:wall + width, wall:wall + width].all()
    labels, count = ndimage.label(m.free)
    assert count == 1
    assert labels[m.start] == labels[m.goal] > 0
    assert m.start == (wall, wall)
    assert m.goal == (size - wall - 1, size - wall - 1)


def test_the_same_lattice_at_several_resolutions_is_the_same_maze():
    lat = carve("braid", 6, 6, np.random.default_rng(3))
    coarse = rasterise(lat, 1, 1)  # 13 x 13
    for width, wall in [(2, 2), (5, 5), (7, 7)]:
        fine = rasterise(lat, width, wall)
        k = width  # width == wall: a uniform scale of the coarse grid
        np.testing.assert_array_equal(fine, np.kron(coarse, np.ones((k, k), bool)))
    a = lattice_maze(carve("rooms", 6, 4, np.random.default_rng(9), room=2), 3, 2, 0.005, "x")
    b = generate("rooms", 2 + 6 * 5, 2 + 4 * 5, rng=np.random.default_rng(9), width=3, wall=2,
                 room=2, cell_size=0.005)
    np.testing.assert_array_equal(a.walls, b.walls)
    assert (a.start, a.goal) == (b.start, b.goal)


def test_centred_marks_sit_in_the_middle_of_the_corner_corridors():
    lat = carve("backtracker", 4, 4, np.random.default_rng(0))
    m = lattice_maze(lat, 15, 4, 0.001, "c", centred=True)  # corridors 15 mm, walls 4 mm
    assert m.start == (4 + 7, 4 + 7)
    assert m.goal == (m.shape[0] - 4 - 8, m.shape[1] - 4 - 8)
    # the ball fits at both cell centres: 7.5 mm to each side of a 15 mm corridor
    assert m.fits(m.start_xy, STEEL_BALL_RADIUS + 1e-4)
    assert m.fits(m.goal_xy, STEEL_BALL_RADIUS + 1e-4)


@pytest.mark.parametrize("kind", ["backtracker", "braid", "rooms"])
def test_large_grids_build_and_stay_connected(kind):
    for n in (150, 300):
        m = generate(kind, n, n, seed=0)
        labels, count = ndimage.label(m.free)
        assert count == 1
        assert labels[m.start] == labels[m.goal]
        # the wall rectangles stay few enough for physics: far fewer than wall cells
        assert len(m.geometry.walls) < m.walls.sum() / 2


def test_bad_wall_and_grid_sizes_are_refused():
    with pytest.raises(LayoutError, match="wall thickness must be a positive integer"):
        generate("backtracker", 21, 21, seed=0, wall=0)
    with pytest.raises(LayoutError, match="wall thickness must be a positive integer"):
        generate("backtracker", 21, 21, seed=0, wall=1.5)
    with pytest.raises(LayoutError, match="too small for corridors 3 cell.* walls 4 cell"):
        generate("braid", 10, 40, seed=0, width=3, wall=4)
    with pytest.raises(LayoutError, match="cannot hold"):
        rasterise(carve("backtracker", 3, 3, np.random.default_rng(0)), 2, 1, shape=(5, 5))


def test_polyline_distance_is_exact():
    line = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = np.array([[0.5, 0.3], [2.0, 0.5], [-1.0, 0.0], [1.5, 2.0], [0.9, 0.5]])
    np.testing.assert_allclose(polyline_distance(pts, line),
                               [0.3, 1.0, 1.0, np.hypot(0.5, 1.0), 0.1], atol=1e-12)


@pytest.mark.parametrize("seed, size", [(0, (0.276, 0.231)), (1, (0.2, 0.2)), (2, (0.3, 0.25)),
                                        (3, (0.22, 0.3))])
def test_generated_boards_are_real_size_and_sound(seed, size):
    m = board(seed=seed, size=size)
    g = m.geometry
    assert m.is_board and g.size == pytest.approx(size)
    assert board_problems(m) == []
    assert 24 <= len(g.holes) <= 48
    assert ((g.holes[:, 2] >= 0.007 - 1e-12) & (g.holes[:, 2] <= 0.0075 + 1e-12)).all()
    thick = np.minimum(g.walls[:, 2] - g.walls[:, 0], g.walls[:, 3] - g.walls[:, 1])
    assert thick.min() >= 0.004 - 1e-9 and thick.max() <= 0.005 + 1e-9
    # holes beside the course: centre within 28 mm, edge at least 1.5 mm off it
    d = polyline_distance(g.holes[:, :2], g.course)
    assert (d <= 0.028 + 1e-9).all() and (d >= g.holes[:, 2] + 0.0015 - 1e-9).all()
    assert len(g.course) >= 8 and course_length(g.course) > 0.3
    np.testing.assert_allclose(m.start_xy, g.course[0])
    np.testing.assert_allclose(m.goal_xy, g.course[-1])


def test_generated_boards_are_seeded():
    a, b = board(seed=5), board(seed=5)
    c = board(rng=np.random.default_rng(5))
    for x in (b, c):
        for field in ("walls", "holes", "course"):
            np.testing.assert_array_equal(a.geometry[field], x.geometry[field])
    assert not np.array_equal(a.geometry.walls, board(seed=6).geometry.walls)


def test_generated_board_bad_input():
    with pytest.raises(LayoutError, match="0.1-1 m a side"):
        board(seed=0, size=(0.05, 0.2))
    with pytest.raises(LayoutError, match="n_holes"):
        board(seed=0, n_holes=(10, 5))
    with pytest.raises(LayoutError, match="only .* holes fit"):
        board(seed=0, size=(0.1, 0.1), n_holes=(200, 200))


def _hard_properties(m) -> list[str]:
    """What keeps a board from being as hard as the hard family asks (measured exactly)."""
    g = m.geometry
    out = board_problems(m)
    w = segment_widths(g, g.course)
    tight = passages(g, g.course, *TIGHT)
    corridor = w[w > TIGHT[1] + 1e-9]
    if not (1.3 * BALL_DIAMETER <= corridor.min() and corridor.max() <= 2.5 * BALL_DIAMETER):
        out.append(f"corridors {corridor.min() / BALL_DIAMETER:.3f}-"
                   f"{corridor.max() / BALL_DIAMETER:.3f} D")
    narrow = w[w <= TIGHT[1] + 1e-9]  # every narrower segment runs through a passage
    if not (narrow >= TIGHT[0] - 1e-9).all():
        out.append(f"a segment of {narrow.min() * 1000:.3f} mm across is no passage")
    if not 35 <= len(g.holes) <= 50:
        out.append(f"{len(g.holes)} holes")
    turns = holes_near_turns(g, g.course)
    if len(turns) < 15 or not all(t.turn_deg >= 90 and 0 < t.gap <= 0.005 for t in turns):
        out.append(f"{len(turns)} holes beyond turns")
    if len(tight) < 2 or not all(0.0002 - 1e-9 <= p.room <= 0.0004 + 1e-9 for p in tight):
        out.append(f"passages {[round(p.room * 1000, 3) for p in tight]} mm a side")
    if not (1.8 <= course_length(g.course) <= 2.2 and 60 <= len(g.course) <= 80):
        out.append(f"course {course_length(g.course):.3f} m, {len(g.course)} waypoints")
    if not all(0.2 - 1e-9 <= s <= 0.3 + 1e-9 for s in g.size):
        out.append(f"size {g.size}")
    return out


def test_hard_boards_are_as_hard_as_asked_and_sound():
    from maze import suite

    boards = suite.layouts("hard")
    assert sum(m.meta["kind"] == "generated" for m in boards) >= 8
    for m in boards:
        assert _hard_properties(m) == [], m.name


@pytest.mark.slow
def test_hard_boards_of_other_seeds_and_sizes_too():
    for seed, size in ((11, (0.276, 0.231)), (12, (0.2, 0.3)), (13, (0.3, 0.3))):
        m = hard_board(seed, size)
        assert _hard_properties(m) == [], (seed, size)
        assert m.meta["generator"] == "hard" and m.meta["seed"] == seed


def test_hard_boards_are_seeded_bitwise():
    a, b = hard_board(3, (0.26, 0.25)), hard_board(3, (0.26, 0.25))
    np.random.seed(1)  # the global generator plays no part
    c = hard_board(rng=np.random.default_rng(3), size=(0.26, 0.25))
    for x in (b, c):
        for field in ("walls", "holes", "course"):
            assert a.geometry[field].tobytes() == x.geometry[field].tobytes()
        assert (a.margin, a.hole_margin) == (x.margin, x.hole_margin)
    assert a.geometry.walls.tobytes() != hard_board(4, (0.26, 0.25)).geometry.walls.tobytes()


def test_hard_board_bad_input():
    with pytest.raises(LayoutError, match="0.1-1 m a side"):
        hard_board(0, (0.05, 0.2))
    with pytest.raises(LayoutError, match="0.15 x 0.15 m board cannot hold a hard course"):
        hard_board(0, (0.15, 0.15))
    with pytest.raises(LayoutError, match="no lattice of 1 held a hard course"):
        hard_board(0, attempts=1)  # seed 0 needs more than one lattice
