"""Safe corridors: free regions at both clearances, holding the plan, overlapping in order."""

from __future__ import annotations

import numpy as np
import pytest

import planners
from maze import Maze
from planners.corridor import HOLE, CorridorError, build_corridor, corridor_of, free_gap

R = 0.00635  # m: the steel ball's radius


def l_board() -> Maze:
    """An L-shaped corridor 24 mm wide (1.9 ball diameters) turning left, a hole just beyond
    the outer corner of the turn, one on the inner side past it."""
    walls = [(-0.06, -0.012, 0.024, -0.008),  # floor of the horizontal leg
             (-0.06, 0.016, -0.004, 0.02),  # its ceiling, up to the turn's inner corner
             (0.024, -0.012, 0.028, 0.06),  # outer wall of the vertical leg
             (-0.008, 0.016, -0.004, 0.06)]  # inner wall of the vertical leg
    holes = [(0.016, 0.0, 0.0072),  # beyond the outer corner of the turn
             (-0.03, 0.0, 0.004)]  # in the horizontal leg, beside the route
    return Maze.from_geometry((0.14, 0.14), walls, holes, start=(-0.052, 0.004),
                              goal=(0.01, 0.05), name="l-board")


def _samples_in(region, rng, n=400):
    lo, hi = region.vertices.min(axis=0), region.vertices.max(axis=0)
    pts = rng.uniform(lo, hi, size=(n * 4, 2))
    return pts[region.contains(pts, 0.0)][:n]


@pytest.fixture(scope="module")
def wooden_plans():
    m = Maze.named("wooden")
    out = []
    for name in ("course",):
        g = planners.build(name, m, seed=0)
        out.append((m, g, g.plan(m.start_xy, m.goal_xy)))
    return out


def test_corridor_holds_the_plan_and_every_region_is_free(wooden_plans):
    rng = np.random.default_rng(0)
    for m, g, path in wooden_plans:
        cor = corridor_of(g, path)
        c, hc = g.cspace.clearance, g.cspace.hole_clearance
        # every point of the plan lies in a region; consecutive regions share a piece's end
        seg = np.hypot(*np.diff(path, axis=0).T)
        s = np.linspace(0.0, seg.sum(), 3000)
        cum = np.r_[0.0, np.cumsum(seg)]
        pts = np.stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])], axis=1)
        assert cor.covers(pts, 1e-9).all()
        for a, b in zip(cor.regions[:-1], cor.regions[1:], strict=True):
            assert a.piece[1] == b.piece[0]
            shared = cor.path[a.piece[1]]
            assert a.contains(shared, 1e-9) and b.contains(shared, 1e-9)
        assert (cor.overlap_areas() > 0).all()
        # exact: GEOS distances of each polygon, and points drawn inside it, keep both
        for r in cor.regions:
            assert free_gap(m.geometry, r.vertices, c, hc) >= -1e-9
            inside = _samples_in(r, rng, 50)
            assert m.geometry.fits(inside, c, hc).all()
        cor.check(m.geometry)


def test_a_hole_beyond_the_turn_is_outside_the_corridor():
    m = l_board()
    g = planners.build("convex", m, clearance=R + 1e-3, hole_clearance=1e-3, seed=0)
    path = g.plan(m.start_xy, m.goal_xy)
    cor = corridor_of(g, path)
    hole = m.geometry.holes[0]
    # the grown disc of the hole past the outer corner meets no region
    ring = hole[:2] + (hole[2] + 1e-3 - 1e-6) * np.stack(
        [np.cos(np.linspace(0, 2 * np.pi, 720)), np.sin(np.linspace(0, 2 * np.pi, 720))], 1)
    inner = hole[:2] + 0.5 * (ring - hole[:2])
    assert not cor.covers(np.vstack([ring, inner, hole[None, :2]]), 0.0).any()
    # and some region has a side facing it (a hard side in the controller)
    assert any((r.kind == HOLE).any() for r in cor.regions)


def test_a_tight_spot_narrows_only_the_regions_next_to_it():
    """A 0.6 mm-wide passage for the ball's centre in the middle of a 9 cm straight: the
    regions away from it stay as wide as the corridor."""
    walls = [(-0.06, -0.0105, 0.06, -0.0065), (-0.06, 0.0225, 0.06, 0.0265),
             (-0.0015, 0.0068, 0.0015, 0.0225)]  # a post from the ceiling down to 6.8 mm
    m = Maze.from_geometry((0.13, 0.06), walls, [], name="tight")
    path = np.array([[-0.045, 0.00015], [0.045, 0.00015]])
    cor = build_corridor(m.geometry, path, R, 0.0)
    widths = []
    for r in cor.regions:
        i0, i1 = r.piece
        mid = 0.5 * (cor.path[i0] + cor.path[i1])
        up = (r.b - r.A @ mid) / np.where(r.A[:, 1] > 1e-9, r.A[:, 1], np.nan)
        widths.append((abs(mid[0]), np.nanmin(np.where(r.A[:, 1] > 1e-9, up, np.nan))))
    far = [w for x, w in widths if x > 0.02]
    near = [w for x, w in widths if x < 0.004]
    assert min(far) > 0.01  # to the ceiling's clearance: about 16 mm above the path
    assert max(near) < 0.002  # under the post
    assert max(r.piece[1] - r.piece[0] for r in cor.regions) >= 1


def test_a_path_through_a_wall_is_refused_by_name():
    m = l_board()
    bad = np.array([[-0.052, 0.004], [-0.045, 0.006], [0.01, 0.05]])  # cuts the inner corner
    with pytest.raises(CorridorError, match=r"segment 1 \(1 -> 2\).*wall or over a hole"):
        build_corridor(m.geometry, bad, R + 1e-3, 1e-3)
    with pytest.raises(CorridorError, match=r"\(K >= 2, 2\)"):
        build_corridor(m.geometry, np.zeros((1, 2)), R, 1e-3)
    with pytest.raises(CorridorError, match="reach"):
        build_corridor(m.geometry, bad[:2], R, 1e-3, reach=-1.0)


def test_a_start_in_the_clearance_band_is_named_and_left_out():
    m = l_board()
    g = planners.build("convex", m, clearance=R + 1e-3, hole_clearance=1e-3, seed=0)
    start = np.array([-0.052, -0.008 + R + 0.0002])  # 0.2 mm off the floor: in the band
    path = g.plan(start, m.goal_xy)
    cor = corridor_of(g, path)
    assert cor.first == 1
    assert any("start" in p and "outside every corridor region" in p for p in cor.problems)
    assert not cor.covers(start[None], 0.0)[0]
    assert cor.covers(path[1:], 1e-9).all()
