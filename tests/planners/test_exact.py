"""Every returned path keeps both clearances, measured with shapely as an independent oracle."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planners
from maze import Maze
from maze.geometry import Geometry
from planners import NoPath

from .conftest import shapely_clearances

TOL = 1e-5  # m: the guarantee, 0.01 mm


def random_board(seed: int) -> Maze:
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(0.08, 0.16, size=2)
    walls = []
    for _ in range(int(rng.integers(2, 7))):
        cx, cy = rng.uniform(-w / 2, w / 2), rng.uniform(-h / 2, h / 2)
        long, thick = rng.uniform(0.01, 0.06), rng.uniform(0.003, 0.006)
        sx, sy = (long, thick) if rng.random() < 0.5 else (thick, long)
        x0, x1 = np.clip([cx - sx / 2, cx + sx / 2], -w / 2, w / 2)
        y0, y1 = np.clip([cy - sy / 2, cy + sy / 2], -h / 2, h / 2)
        if x1 - x0 > 1e-3 and y1 - y0 > 1e-3:
            walls.append((x0, y0, x1, y1))
    g = Geometry((w, h), walls)
    holes = []
    for _ in range(int(rng.integers(0, 5))):
        r = rng.uniform(0.004, 0.008)
        p = rng.uniform([-w / 2 + r, -h / 2 + r], [w / 2 - r, h / 2 - r])
        if g.wall_distance(p, edge=False) > r and all(
                np.hypot(*(p - q[:2])) > r + q[2] for q in holes):
            holes.append((p[0], p[1], r))
    return Maze.from_geometry((w, h), walls, holes, name=f"random-{seed}")


@pytest.mark.parametrize("name", ["convex", "attraction", "astar", "prm", "quadtree"])
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), clearance=st.floats(0.002, 0.008),
       hole_clearance=st.floats(0.0, 0.003))
def test_every_segment_keeps_the_clearances(name, seed, clearance, hole_clearance):
    m = random_board(seed)
    try:
        g = planners.build(name, m, clearance=clearance, hole_clearance=hole_clearance, seed=0,
                           **({"samples": 800} if name == "prm" else {}))
    except ValueError:  # the clearances leave no room on this board: refused, not planned
        return
    cs = g.cspace
    rng = np.random.default_rng(seed)
    pts = cs.sample(rng, 16)
    e = g.edges[:200]
    for a, b in zip(g.nodes[e[:, 0]], g.nodes[e[:, 1]], strict=True):
        wall, hole = shapely_clearances(m, np.stack([a, b]))
        assert wall >= clearance - TOL and hole >= hole_clearance - TOL
    for p, q in zip(pts[:8], pts[8:], strict=True):
        for shortcut in (False, True):
            try:
                path = g.plan(p, q, shortcut=shortcut)
            except NoPath:
                continue
            wall, hole = shapely_clearances(m, path)
            assert wall >= clearance - TOL, (name, seed, wall)
            assert hole >= hole_clearance - TOL, (name, seed, hole)


def test_grid_cells_of_any_size_keep_the_clearance():
    for cell in (0.001, 0.005, 0.05):
        text = "#######\n#.....#\n#.###.#\n#.....#\n#######\n"
        scale = max(1, int(round(0.02 / cell)))
        rows = ["".join(ch * scale for ch in row) for row in text.split()]
        m = Maze.from_ascii("\n".join(row for row in rows for _ in range(scale)),
                            name=f"ring-{cell}")
        m = Maze.from_array(m.walls, cell_size=cell, name=f"ring-{cell}")
        g = planners.build("convex", m)
        pts = g.cspace.sample(np.random.default_rng(0), 10)
        for p, q in zip(pts[:5], pts[5:], strict=True):
            path = g.plan(p, q, shortcut=True)
            wall, _ = shapely_clearances(m, path)
            assert wall >= g.cspace.clearance - TOL
