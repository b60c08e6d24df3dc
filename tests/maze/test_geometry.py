"""maze/geometry.py: the one exact engine (distances, fits, line of sight, regions)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maze.geometry import EPS, Geometry, LayoutError, Raster, merge_cells

# A 20 x 10 cm board: one wall strip in the middle of the left half, one hole on the right.
G = Geometry((0.2, 0.1), walls=[(-0.06, -0.05, -0.05, 0.02)], holes=[(0.05, 0.0, 0.01)])


def test_wall_distance_is_exact_to_rectangles_and_the_frame():
    # beside the strip, above its top, at its corner diagonal, near the frame
    assert G.wall_distance((-0.04, 0.0)) == pytest.approx(0.01)
    assert G.wall_distance((-0.055, 0.03)) == pytest.approx(0.01)
    assert G.wall_distance((-0.04, 0.03)) == pytest.approx(math.hypot(0.01, 0.01))
    assert G.wall_distance((0.095, 0.0)) == pytest.approx(0.005)  # the frame's edge
    assert G.wall_distance((-0.055, 0.0)) == 0.0  # inside the wall
    assert G.wall_distance((-0.04, 0.0), edge=False) == pytest.approx(0.01)


def test_hole_distance_and_the_centre_rule():
    assert G.hole_distance((0.05, 0.02)) == pytest.approx(0.01)
    assert G.hole_distance((0.05, 0.005)) == 0.0
    assert G.hole_at((0.05, 0.0099)) == 0  # the centre over the disc: it falls
    assert G.hole_at((0.05, 0.0101)) == -1  # beside the rim: it rolls on
    assert np.isinf(Geometry((0.1, 0.1)).hole_distance((0.0, 0.0)))


def test_fits_keeps_both_clearances():
    r = 0.00635
    assert G.fits((0.0, 0.0), r, 0.001)
    assert not G.fits((-0.05 + 0.005 - 0.06, 0.0), r)  # too close to the strip's left side
    assert not G.fits((0.05, 0.0105), r, 0.001)  # 0.5 mm outside the hole, 1 mm asked
    assert G.fits((0.05, 0.0111), r, 0.001)


def test_segment_clear_agrees_with_dense_sampling():
    rng = np.random.default_rng(0)
    a = rng.uniform((-0.1, -0.05), (0.1, 0.05), size=(400, 2))
    b = rng.uniform((-0.1, -0.05), (0.1, 0.05), size=(400, 2))
    clear = G.segment_clear(a, b, 0.004, 0.002)
    t = np.linspace(0.0, 1.0, 801)[None, :, None]
    pts = a[:, None, :] + t * (b - a)[:, None, :]
    sampled = G.fits(pts.reshape(-1, 2), 0.004, 0.002).reshape(400, -1).all(axis=1)
    # exact never says clear where a sample touches; it may refuse a segment whose closest
    # approach falls between samples (within the sampling step)
    assert not (clear & ~sampled).any()
    step = np.hypot(*(b - a).T) / 800
    disagree = ~clear & sampled
    assert (step[disagree] > 0).all() and disagree.mean() < 0.02


def test_regions_split_where_the_ball_cannot_pass():
    # a wall across the whole board leaves a 5 mm gap at the top: too narrow for the ball
    g = Geometry((0.2, 0.1), walls=[(-0.005, -0.05, 0.005, 0.045)])
    assert len(g.regions(0.00635)) == 2
    assert len(g.regions(0.002)) == 1


def test_nearest_fit_moves_a_point_just_out_of_a_wall():
    p = G.nearest_fit((-0.049, 0.0), 0.00635)
    assert p is not None and G.fits(p, 0.00635)
    assert np.hypot(*(p - (-0.049, 0.0))) < 0.0075


def test_raster_round_trip_and_merged_cells():
    r = Raster.over((0.2, 0.1), 0.01)
    ij = r.pixel_of(np.array([[0.001, 0.001], [-0.095, 0.045]]))
    back = r.centre(ij)
    assert np.all(np.abs(back - [[0.005, 0.005], [-0.095, 0.045]]) < 1e-12 + EPS)
    cells = np.zeros((4, 6), bool)
    cells[1:3, 1:5] = True
    rects = merge_cells(cells)
    assert len(rects) == 1


def test_bad_geometry_is_refused_by_name():
    with pytest.raises(LayoutError, match="size"):
        Geometry((0.1, -0.1))
    with pytest.raises(LayoutError, match="walls"):
        Geometry((0.1, 0.1), walls=[(0.02, 0.0, 0.01, 0.01)])  # x_max < x_min
