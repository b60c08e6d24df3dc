import numpy as np
import pytest
import shapely
from hypothesis import given, settings

from maze import Maze
from planners.cspace import DEFAULT_CLEARANCE, CSpace, curvature_margin, necks

from .conftest import BALL, SLACK, hole_passage, layouts, walls_passage


@settings(max_examples=10, deadline=None)
@given(layouts)
def test_generated_layouts_stay_one_piece(m):
    cs = CSpace(m)
    assert cs.n_components == 1
    centres = m.cell_to_world(m.free_cells())
    assert cs.is_free(centres).all()


@pytest.mark.parametrize("name", ["holes", "classic"])
def test_free_pixels_keep_the_clearances_exactly(name):
    m = Maze.named(name)
    cs = CSpace(m)
    pts = cs.free_pixel_centres()
    g = m.geometry
    walls = shapely.union_all(shapely.box(*g.walls.T))
    d = shapely.distance(walls, shapely.points(pts))
    hw, hh = g.half
    edge = np.minimum(hw - np.abs(pts[:, 0]), hh - np.abs(pts[:, 1]))
    assert np.minimum(d, edge).min() >= DEFAULT_CLEARANCE - 1e-9
    if len(g.pits):
        dp = shapely.distance(shapely.union_all(shapely.box(*g.pits.T)), shapely.points(pts))
        assert dp.min() >= cs.hole_clearance - 1e-9


def test_resolution_follows_the_narrowest_neck():
    m = walls_passage()
    cs = CSpace(m, BALL)
    assert cs.info["narrowest_neck"] == pytest.approx(2 * SLACK, abs=1e-9)
    assert cs.res <= 2 * SLACK / 1.5
    assert cs.n_components == 1  # the passage is open on the raster
    wide = CSpace(m, BALL, res=0.002)  # a coarse raster closes it
    assert wide.n_components == 2
    found = necks(m.geometry, BALL, 0.001, 0.01)
    assert len(found["width"]) >= 1 and m.geometry.fits(found["point"], BALL, 0.001).all()


def test_margin_bounds_the_dip_between_pixel_centres():
    # a point inside a square whose corners keep R + margin from a disc's centre keeps R
    rng = np.random.default_rng(0)
    for radius, res in ((0.00635, 0.0003), (0.001, 0.002), (0.0, 0.001)):
        m = curvature_margin(res, radius)
        corners = rng.uniform(-0.02, 0.02, size=(5000, 2))
        sq = corners[:, None, :] + np.array([[0, 0], [res, 0], [0, res], [res, res]])
        ok = (np.linalg.norm(sq, axis=2) >= radius + m).all(axis=1)
        x = corners[ok] + rng.uniform(0, res, size=(int(ok.sum()), 2))
        assert (np.linalg.norm(x, axis=1) >= radius - 1e-12).all()


def test_line_of_sight_is_the_geometry_engine():
    m = hole_passage()
    cs = CSpace(m, BALL)
    rng = np.random.default_rng(1)
    a, b = cs.sample(rng, 300), cs.sample(rng, 300)
    np.testing.assert_array_equal(cs.line_of_sight(a, b),
                                  m.geometry.segment_clear(a, b, BALL, cs.hole_clearance))
    assert [cs.line_of_sight(p, q) for p, q in zip(a[:20], b[:20], strict=True)] == \
        cs.line_of_sight(a[:20], b[:20]).tolist()


def test_transforms_round_trip():
    cs = CSpace(Maze.named("rooms"))
    xy = np.random.default_rng(1).uniform(-0.1, 0.1, size=(50, 2))
    np.testing.assert_allclose(cs.to_world(cs.to_px(xy)), xy, atol=1e-12)
    ij = np.array([[0, 0], [10, 20]])
    np.testing.assert_array_equal(cs.pixel_of(cs.px_centre(ij)), ij)


@pytest.mark.parametrize("kw, words", [
    ({"clearance": -1.0}, "clearance=-1.0"),
    ({"clearance": float("nan")}, "clearance=nan"),
    ({"hole_clearance": -0.001}, "hole_clearance=-0.001"),
    ({"clearance": 0.5}, "clearance=0.5 m leaves no free space"),
    ({"clearance": 0.3}, "no free space"),
])
def test_bad_clearances_named(kw, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(")):
        CSpace(Maze.named("open"), **kw)


def test_hole_clearance_that_closes_everything_is_named():
    m = hole_passage()
    with pytest.raises(ValueError, match="hole_clearance"):
        CSpace(m, BALL, hole_clearance=0.1)
