"""The world at any resolution: one metric layout drawn on grids of 1 to 20 mm cells.

A serpentine corridor of a given width (in ball diameters) with walls at least 4 mm thick is
rasterised at each cell size; every part of the world must work on every one of them: env
construction, starts and goals where the ball fits, local hops, maps, pictures, the physics key
of the learned-dynamics cache.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from maze import Maze
from maze.geometry import STEEL_BALL_RADIUS

D = 2 * STEEL_BALL_RADIUS
CELLS_MM = (1, 2, 5, 10, 20)
WIDTHS_D = (1.2, 1.5, 2.0, 3.0, 4.0)


def serpentine(cell: float, width: float, lanes: int = 4, length: float = 0.16) -> Maze | None:
    """The serpentine at ``cell`` metres per cell with corridors ``width`` metres wide, or None
    where the grid cannot draw that width within 15 % (or narrower than 1.1 ball diameters)."""
    k = max(1, round(width / cell))
    if abs(k * cell - width) > 0.15 * width or k * cell < 1.1 * D:
        return None
    t = max(1, int(np.ceil(0.004 / cell)))  # walls of at least 4 mm
    lane_len = max(int(round(length / cell)), 3 * k)
    rows = t + lanes * (k + t)
    cols = t + lane_len + k + t
    walls = np.ones((rows, cols), dtype=bool)
    for i in range(lanes):
        r0 = t + i * (k + t)
        walls[r0:r0 + k, t:cols - t] = False  # the lane
        if i + 1 < lanes:  # the turn down to the next lane, at alternating ends
            c0 = cols - t - k if i % 2 == 0 else t
            walls[r0 + k:r0 + k + t, c0:c0 + k] = False
        # close the lane's far end where the turn is not, so the route is one corridor
    start = (t + k // 2, t + k // 2)
    last = t + (lanes - 1) * (k + t)
    goal = (last + k // 2, cols - t - k // 2 - 1 if (lanes - 1) % 2 == 0 else t + k // 2)
    return Maze.from_array(walls, start=start, goal=goal, cell_size=cell,
                           name=f"serpentine-c{cell * 1000:g}mm-w{width / D:g}d")


FAMILY = [m for c in CELLS_MM for w in WIDTHS_D
          if (m := serpentine(c / 1000.0, w * D)) is not None]


def test_the_family_spans_cells_and_widths():
    cells = {round(m.cell_size * 1000) for m in FAMILY}
    assert cells == set(CELLS_MM)
    widths = sorted({float(m.name.split("-w")[1][:-1]) for m in FAMILY})
    assert widths[0] == 1.2 and widths[-1] == 4.0
    assert len(FAMILY) >= 15


@pytest.mark.parametrize("m", FAMILY, ids=lambda m: m.name)
def test_env_builds_and_places_the_ball_where_it_fits(m):
    env = gym.make("Labyrinth-v0", maze=m)
    base = env.unwrapped
    r = base.board.ball.radius
    g = m.geometry
    rng = np.random.default_rng(0)
    try:
        # The layout's own start and goal (cell centres) are moved to where the ball fits.
        obs, _ = env.reset(seed=0)
        assert g.wall_distance(base.start) >= r and g.hole_at(base.start) < 0
        assert np.linalg.norm(base.start - m.start_xy) < max(m.cell_size, D)
        for _ in range(50):
            obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            assert g.wall_distance(obs["achieved_goal"]) >= r - 5e-4  # never inside a wall
        # Random starts and goals: anywhere the ball fits, goals in the start's region.
        free = m.with_start_goal(None, None)
        env2 = gym.make("Labyrinth-v0", maze=free)
        regions = free.geometry.regions(r + 1e-4)
        for seed in range(5):
            env2.reset(seed=seed)
            s, goal = env2.unwrapped.start, env2.unwrapped.goal
            assert g.fits(s, r) and g.fits(goal, r)
            import shapely

            owner = [i for i, p in enumerate(regions) if p.distance(shapely.Point(*s)) < 1e-3]
            assert owner and regions[owner[0]].distance(shapely.Point(*goal)) < 1e-3
        env2.close()
    finally:
        env.close()


@pytest.mark.parametrize("m", FAMILY[::3], ids=lambda m: m.name)
def test_local_hops_stay_in_sight(m):
    env = gym.make("LabyrinthLocal-v0", maze=m)
    base = env.unwrapped
    for seed in range(8):
        env.reset(seed=seed)
        hop = np.linalg.norm(base.goal - base.start)
        assert 2 * base.goal_tolerance <= hop <= base.max_goal_dist + 1e-9
        assert m.geometry.segment_clear(base.start, base.goal, base.clearance, base.margin)
    env.close()


@pytest.mark.parametrize("m", FAMILY[::4], ids=lambda m: m.name)
def test_map_observation_is_free_share_at_a_ball_scale(m):
    env = gym.make("Labyrinth-v0", maze=m, include_map=True)
    base = env.unwrapped
    obs, _ = env.reset(seed=0)
    vec = obs["observation"][16:]
    assert base.map_cell >= base.board.ball.radius - 1e-12
    assert vec.size <= (m.size_m[0] / base.map_cell + 1) * (m.size_m[1] / base.map_cell + 1)
    assert 0.0 <= vec.min() and vec.max() <= 1.0
    assert env.observation_space.contains(obs)
    # The free share of the whole map equals the layout's free area share (within a sample).
    free_share = 1.0 - m.walls.mean()
    assert abs(vec.mean() - free_share) < 0.1
    env.close()


def test_same_physics_key_at_every_resolution():
    from controllers.base import Physics

    keys = set()
    for m in (FAMILY[0], FAMILY[-1]):
        env = gym.make("Labyrinth-v0", maze=m)
        keys.add(Physics.of_env(env).key())
        env.close()
    assert len(keys) == 1  # the learned-dynamics cache does not depend on the layout


@pytest.mark.parametrize("m", [FAMILY[0], FAMILY[-1]], ids=lambda m: m.name)
def test_pictures_at_any_resolution(m, tmp_path):
    import cv2

    from maze.render import layout_png

    path = layout_png(m, tmp_path / "board.png")
    img = cv2.imread(str(path))[..., ::-1]
    wall = np.all(np.abs(img.astype(int) - (59, 47, 47)) < 12, axis=-1)
    floor = np.all(np.abs(img.astype(int) - (233, 220, 192)) < 12, axis=-1)
    assert wall.mean() > 0.05 and floor.mean() > 0.05
