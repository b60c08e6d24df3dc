import cv2
import numpy as np
import pytest
from hypothesis import given, settings

from maze import Maze, generate
from planners.cspace import DEFAULT_CLEARANCE, CSpace

from .conftest import layouts


@settings(max_examples=15, deadline=None)
@given(layouts)
def test_one_cell_corridors_stay_connected(m):
    cs = CSpace(m)
    # generated layouts are connected, so their C-space must be one piece
    assert cs.n_components == 1
    centres = m.cell_to_world(m.free_cells())
    assert cs.is_free(centres).all()


def test_corridor_strip_is_two_pixels_wide():
    m = generate("backtracker", 9, 9, seed=0)
    cs = CSpace(m)
    # a 2 cm corridor leaves 20 - 2 * 7.35 = 5.3 mm for the centre: two 2 mm pixels
    for r, c in m.free_cells():
        block = cs.free_px[r * 10:(r + 1) * 10, c * 10:(c + 1) * 10]
        assert 0 < block.any(axis=1).sum()
        assert block.sum(axis=0).max() <= 10


@pytest.mark.parametrize("metric", ["square", "disc"])
def test_free_pixels_keep_the_clearance(metric):
    m = Maze.named("holes")
    cs = CSpace(m, metric=metric)
    # exact distance from pixel centres to obstacle pixel edges, on a 5x finer raster
    fine = (m.raster(50) == 255).astype(np.uint8)
    d = cv2.distanceTransform(np.pad(fine, 1), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    rows, cols = np.nonzero(cs.free_px)
    metres = d[rows * 5 + 2, cols * 5 + 2] * (m.cell_size / 50)
    assert metres.min() >= DEFAULT_CLEARANCE - 0.0005  # within the documented corner error


def test_line_of_sight_vectorised_matches_single_calls():
    m = Maze.named("classic")
    cs = CSpace(m)
    rng = np.random.default_rng(0)
    free = cs.free_pixel_centres()
    a = free[rng.integers(len(free), size=200)]
    b = free[rng.integers(len(free), size=200)]
    many = cs.line_of_sight(a, b)
    assert many.dtype == bool and many.shape == (200,)
    assert [cs.line_of_sight(p, q) for p, q in zip(a, b, strict=True)] == many.tolist()
    assert many.any() and not many.all()


def test_line_of_sight_blocked_by_a_wall_free_along_a_corridor():
    m = Maze.from_ascii("#####\n#...#\n#.#.#\n#...#\n#####\n")
    cs = CSpace(m)
    top_l, top_r = m.cell_to_world((1, 1)), m.cell_to_world((1, 3))
    bottom_r = m.cell_to_world((3, 3))
    assert cs.line_of_sight(top_l, top_r)
    assert not cs.line_of_sight(top_l, bottom_r)  # through the middle block


def test_transforms_round_trip():
    cs = CSpace(Maze.named("rooms"))
    xy = np.random.default_rng(1).uniform(-0.1, 0.1, size=(50, 2))
    np.testing.assert_allclose(cs.to_world(cs.to_px(xy)), xy, atol=1e-12)
    ij = np.array([[0, 0], [10, 20]])
    np.testing.assert_array_equal(cs.pixel_of(cs.px_centre(ij)), ij)


def test_bad_clearance_refused():
    m = Maze.named("open")
    with pytest.raises(ValueError, match="clearance"):
        CSpace(m, clearance=-1.0)
    with pytest.raises(ValueError, match="no room"):
        CSpace(m, clearance=0.5)
