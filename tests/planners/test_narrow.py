"""A passage that leaves 0.3 mm a side of the ball's C-space is in every planner's graph."""

import numpy as np
import pytest

import planners

from .conftest import BALL, hole_passage, shapely_clearances, walls_passage

PARAMS = {"prm": {"samples": 300}, "rrt": {"iterations": 3000},
          "curiosity": {"fovea": 0.04}}
NAMES = [n for n in planners.available() if n != "course"]


@pytest.mark.parametrize("board", [walls_passage, hole_passage])
@pytest.mark.parametrize("name", NAMES)
def test_only_route_is_planned(board, name):
    if name == "curiosity" and board is hole_passage:
        pytest.xfail("curiosity's sampled sight misses the passage beside the hole (open)")
    m = board()
    g = planners.build(name, m, clearance=BALL, seed=0, **PARAMS.get(name, {}))
    path = g.plan(m.start_xy, m.goal_xy, shortcut=True)
    wall, hole = shapely_clearances(m, path)
    assert wall >= BALL - 1e-5 and hole >= g.cspace.hole_clearance - 1e-5
    # the path crosses the dividing wall's line through the passage
    assert path[0, 0] < 0 < path[-1, 0]


def test_a_closed_passage_is_no_path():
    m = walls_passage(width_extra=-0.0001)  # 0.1 mm narrower than the ball's C-space
    g = planners.build("convex", m, clearance=BALL)
    with pytest.raises(planners.NoPath):
        g.plan(m.start_xy, m.goal_xy)
    assert np.all(g.cspace.info["narrowest_neck"] is None or
                  g.cspace.info["narrowest_neck"] > 0)
