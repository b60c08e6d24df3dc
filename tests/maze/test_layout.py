"""Layouts: parsing, loaders, geometry, built-ins and generators."""

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from maze import LayoutError, Maze, generate, load_maze

SMALL = """\
cell_size: 0.03
name: tiny
#####
#S.G#
#.O.#
#####
"""


def test_ascii_parses_walls_holes_start_goal_and_header():
    m = Maze.from_ascii(SMALL)
    assert m.shape == (4, 5)
    assert m.cell_size == pytest.approx(0.03)
    assert m.name == "tiny"
    assert m.start == (1, 1) and m.goal == (1, 3)
    assert m.holes.sum() == 1 and m.holes[2, 2]
    assert m.walls.sum() == 4 * 5 - 6
    assert m.size_m == pytest.approx((0.15, 0.12))
    np.testing.assert_array_equal(m.free, ~m.walls & ~m.holes)
    assert len(m.free_cells()) == 5


def test_round_trip_through_text():
    m = Maze.named("holes")
    m2 = Maze.from_ascii(m.to_ascii())
    np.testing.assert_array_equal(m.walls, m2.walls)
    np.testing.assert_array_equal(m.holes, m2.holes)
    assert (m.start, m.goal, m.cell_size) == (m2.start, m2.goal, m2.cell_size)


def test_cell_world_conventions():
    m = Maze.from_ascii(SMALL)  # 4 rows x 5 cols of 3 cm
    # top-left cell centre: x = -2.5 cells + 0.5, y = +2 cells - 0.5
    np.testing.assert_allclose(m.cell_to_world((0, 0)), [-0.06, 0.045])
    # +x is increasing column, +y is decreasing row
    a, b = m.cell_to_world((1, 1)), m.cell_to_world((1, 2))
    assert b[0] > a[0] and b[1] == a[1]
    c = m.cell_to_world((2, 1))
    assert c[1] < a[1]
    cells = m.free_cells()
    np.testing.assert_array_equal(m.world_to_cell(m.cell_to_world(cells)), cells)
    assert not m.contains((1.0, 0.0))


def test_raster_values_and_scale():
    m = Maze.from_ascii(SMALL)
    img = m.raster(4)
    assert img.shape == (16, 20) and img.dtype == np.uint8
    assert img[0, 0] == 0 and img[4 + 1, 4 + 1] == 255 and img[2 * 4 + 1, 2 * 4 + 1] == 128


def test_distance_map_and_segment_clearance():
    m = Maze.named("open")
    centre = m.cell_to_world((6, 6))
    assert m.clearance_at(centre) > 0.1  # far from every wall of the empty box
    edge = m.cell_to_world((1, 1))
    assert m.clearance_at(edge) == pytest.approx(0.01, abs=0.0015)
    assert m.segment_clear(m.cell_to_world((2, 2)), m.cell_to_world((11, 11)), 0.007)
    classic = Maze.named("classic")
    # (1,1) -> (3,1) crosses the wall block at (2,1)
    assert not classic.segment_clear(classic.cell_to_world((1, 1)),
                                     classic.cell_to_world((3, 1)), 0.007)


@pytest.mark.parametrize("name", [n for n in Maze.names() if not Maze.named(n).is_board])
def test_builtin_layouts_are_walled_and_connected(name):
    m = Maze.named(name)
    assert m.walls[0].all() and m.walls[-1].all() and m.walls[:, 0].all() and m.walls[:, -1].all()
    labels, n = ndimage.label(m.free)
    assert n == 1, f"{name}: free space falls into {n} pieces"
    if m.start is not None and m.goal is not None:
        assert labels[m.start] == labels[m.goal]


def test_builtin_set_and_sizes():
    names = Maze.names()
    for needed in ("classic", "open", "rooms", "spiral", "holes", "large"):
        assert needed in names
    assert Maze.named("large").shape[0] >= 25
    assert 12 <= Maze.named("classic").shape[0] <= 16
    assert Maze.named("holes").holes.sum() >= 3
    assert Maze.named("open").walls[1:-1, 1:-1].sum() == 0


def test_loaders_npy_png_txt(tmp_path):
    m = Maze.named("classic")
    np.save(tmp_path / "a.npy", m.walls.astype(np.uint8))
    cv2.imwrite(str(tmp_path / "a.png"), np.where(m.walls, 0, 255).astype(np.uint8))
    (tmp_path / "a.txt").write_text(m.to_ascii())
    for suffix in ("npy", "png", "txt"):
        loaded = Maze.from_file(tmp_path / f"a.{suffix}")
        np.testing.assert_array_equal(loaded.walls, m.walls)
    assert load_maze(str(tmp_path / "a.txt")).start == m.start
    assert load_maze("classic").name == "classic"


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("####\n#S.#\n#..\n####\n", "line 3: row has 3 characters"),
        ("####\n#S.#\n#.x#\n####\n", "line 3, column 3: unknown character 'x'"),
        ("####\n####\n", "no free cell"),
        ("####\n#SS#\n####\n", "2 starts"),
        ("####\n#GG#\n#S.#\n####\n", "2 goals"),
        ("cell_size: big\n####\n#S.#\n####\n", "cell_size is not a number"),
        ("cell_size: -1\n####\n#S.#\n####\n", "cell_size must be a positive"),
    ],
)
def test_bad_ascii_is_refused_with_the_reason(text, fragment):
    with pytest.raises(LayoutError, match=None) as err:
        Maze.from_ascii(text, source="bad.txt")
    assert fragment in str(err.value)
    assert "bad.txt" in str(err.value)
    assert isinstance(err.value, ValueError)


def test_start_or_goal_on_wall_or_hole_refused():
    walls = np.ones((4, 4), bool)
    walls[1:3, 1:3] = False
    holes = np.zeros_like(walls)
    holes[2, 2] = True
    with pytest.raises(LayoutError, match="start .* on a wall"):
        Maze.from_array(walls, start=(0, 0))
    with pytest.raises(LayoutError, match="goal .* on a hole"):
        Maze.from_array(walls, holes, goal=(2, 2))
    with pytest.raises(LayoutError, match="outside"):
        Maze.from_array(walls, start=(9, 9))


def test_bad_files_are_refused(tmp_path):
    grey = np.full((6, 6), 255, np.uint8)
    grey[2, 3] = 100
    cv2.imwrite(str(tmp_path / "grey.png"), grey)
    with pytest.raises(LayoutError, match=r"grey.png: image is not binary: pixel \(row 2, col 3\)"):
        Maze.from_file(tmp_path / "grey.png")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(LayoutError, match="junk.png: unreadable image"):
        Maze.from_file(tmp_path / "junk.png")
    np.save(tmp_path / "three.npy", np.array([[0, 1], [2, 0]]))
    with pytest.raises(LayoutError, match="three.npy: .*0/1, found value 2"):
        Maze.from_file(tmp_path / "three.npy")
    with pytest.raises(LayoutError, match="no such layout file"):
        Maze.from_file(tmp_path / "missing.txt")
    (tmp_path / "a.bmp").write_bytes(b"x")
    with pytest.raises(LayoutError, match="unknown layout format '.bmp'"):
        Maze.from_file(tmp_path / "a.bmp")
    with pytest.raises(LayoutError, match="unknown layout 'nope'; built-in layouts: classic"):
        Maze.named("nope")


@settings(max_examples=30, deadline=None)
@given(
    kind=st.sampled_from(["backtracker", "braid", "rooms"]),
    rows=st.integers(5, 31),
    cols=st.integers(5, 31),
    width=st.integers(1, 2),
    seed=st.integers(0, 10_000),
)
def test_generated_layouts_are_connected_and_seeded(kind, rows, cols, width, seed):
    if (rows - 1) // (width + 1) < 1 or (cols - 1) // (width + 1) < 1:
        return
    m = generate(kind, rows, cols, seed=seed, width=width)
    assert m.shape == (rows, cols)
    labels, n = ndimage.label(m.free)
    assert n == 1
    assert labels[m.start] == labels[m.goal] > 0
    again = generate(kind, rows, cols, seed=seed, width=width)
    np.testing.assert_array_equal(m.walls, again.walls)


def test_backtracker_is_a_perfect_maze_and_braid_adds_loops():
    perfect = generate("backtracker", 21, 21, seed=3)
    braid = generate("braid", 21, 21, seed=3, loops=1.0)
    # A perfect maze on the corridor lattice is a tree: passages = lattice cells - 1.
    n_cells = 10 * 10
    passages = perfect.free.sum() - n_cells
    assert passages == n_cells - 1
    assert braid.free.sum() - n_cells > n_cells - 1
    assert not np.array_equal(generate("backtracker", 21, 21, seed=4).walls, perfect.walls)


def test_generator_bad_input():
    with pytest.raises(LayoutError, match="unknown generator 'x'; known: backtracker"):
        generate("x", 11, 11, seed=0)
    with pytest.raises(LayoutError, match="too small"):
        generate("backtracker", 2, 9, seed=0)
    with pytest.raises(LayoutError, match="loops must be in"):
        generate("braid", 11, 11, seed=0, loops=2)


# ---------------------------------------------------------------------------- courses on boards
_GATE = 2 * 0.00635 + 2 * 0.00028  # a gap that leaves the steel ball 0.28 mm a side


def _gate_board(**kw) -> Maze:
    """A 0.2 x 0.1 m board: a cross wall with a gap of 0.28 mm a side, the course through it."""
    walls = [(-0.0025, -0.05, 0.0025, -_GATE / 2), (-0.0025, _GATE / 2, 0.0025, 0.05)]
    course = [(-0.08, 0.02), (-0.03, 0.0), (0.03, 0.0), (0.08, -0.02)]
    return Maze.from_geometry((0.2, 0.1), walls, kw.pop("holes", ()), course=course, **kw)


def test_start_and_goal_default_to_the_course_ends(tmp_path):
    m = _gate_board()
    np.testing.assert_array_equal(m.start_xy, m.course[0])
    np.testing.assert_array_equal(m.goal_xy, m.course[-1])
    path = tmp_path / "board.yaml"
    path.write_text("size: [200, 100]\nunits: mm\ncourse:\n  - [-80, 20]\n  - [80, -20]\n")
    f = Maze.from_file(path)
    np.testing.assert_allclose(f.start_xy, (-0.08, 0.02))
    np.testing.assert_allclose(f.goal_xy, (0.08, -0.02))
    given = _gate_board(start=(-0.07, 0.0))  # a given start stays, the goal still defaults
    np.testing.assert_array_equal(given.start_xy, (-0.07, 0.0))
    np.testing.assert_array_equal(given.goal_xy, given.course[-1])
    path.write_text("size: [200, 100]\nunits: mm\nwalls:\n  - [-90, 10, -70, 30]\n"
                    "course:\n  - [-80, 20]\n  - [80, -20]\n")
    with pytest.raises(LayoutError, match=r"start \(the course's first waypoint, .*course\[0\]"
                       r".* lies on a wall"):
        Maze.from_file(path)


def test_a_board_without_margins_gets_the_largest_that_keeps_its_course_open(caplog):
    with caplog.at_level("INFO", logger="maze.layout"):
        m = _gate_board()
    assert m.margin == pytest.approx(0.00013, abs=1e-12)  # 0.28 mm less 0.15 mm, at most 1 mm
    assert m.hole_margin == pytest.approx(0.001)  # no holes: the default
    g = m.geometry
    c = g.course
    assert g.segment_clear(c[:-1], c[1:], 0.00635 + m.margin, m.hole_margin).all()
    assert not g.segment_clear(c[1], c[2], 0.00635 + 0.001)  # the default margin closes it
    note = caplog.text
    assert "segment 1 (1 -> 2)" in note and "0.280 mm" in note and "walls[" in note
    assert "near (0.0, " in note or "near (-2.5, " in note or "near (2.5, " in note
    # given margins are kept as given; a board whose course is open at 1 mm keeps 1 mm
    assert _gate_board(margin=0.0001).margin == 0.0001
    wide = Maze.from_geometry((0.2, 0.1), (), (), course=[(-0.05, 0.0), (0.05, 0.0)])
    assert wide.margin == 0.001 and "margin" not in wide.meta
    # a hole 0.6 mm off the course lowers the hole margin to 0.45 mm
    near = _gate_board(holes=[(0.015, 0.0006 + 0.0072, 0.0072)])
    assert near.hole_margin == pytest.approx(0.00045, abs=1e-12)
    # the margins travel with the board (copies, YAML)
    again = Maze.from_yaml(m.to_yaml())
    assert (again.margin, again.hole_margin) == (m.margin, m.hole_margin)
    assert m.with_points((-0.07, 0.0), None).margin == m.margin


def test_a_course_through_a_wall_is_named(caplog):
    walls = [(-0.01, -0.05, 0.01, 0.05)]
    with caplog.at_level("WARNING", logger="maze.layout"):
        m = Maze.from_geometry((0.2, 0.1), walls, (), course=[(-0.08, 0.0), (-0.05, 0.0),
                                                              (0.05, 0.0), (0.08, 0.0)])
    assert "course segment 1 (1 -> 2" in caplog.text and "runs through walls[0]" in caplog.text
    assert m.margin == 0.001  # the open segments keep 1 mm
