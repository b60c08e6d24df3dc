import numpy as np
import pytest

import planners
from maze import Maze
from planners import NoPath, WaypointGraph


@pytest.fixture(scope="module")
def classic():
    return Maze.named("classic")


@pytest.fixture(scope="module")
def convex(classic):
    return planners.build("convex", classic)


def test_plan_ends_at_start_and_goal_in_sight(classic, convex):
    s, g = classic.cell_to_world(classic.start), classic.cell_to_world(classic.goal)
    path = convex.plan(s, g)
    np.testing.assert_allclose(path[0], s)
    np.testing.assert_allclose(path[-1], g)
    assert convex.cspace.line_of_sight(path[:-1], path[1:]).all()
    short = convex.plan(s, g, shortcut=True)
    length = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).sum()  # noqa: E731
    assert length(short) <= length(path) + 1e-12
    assert convex.cspace.line_of_sight(short[:-1], short[1:]).all()


def test_bad_start_and_goal_named(classic, convex):
    w, h = classic.size_m
    free = classic.cell_to_world(classic.start)
    with pytest.raises(ValueError, match="start .* outside the board"):
        convex.plan((w, 0.0), free)
    wall = classic.cell_to_world((0, 0))
    with pytest.raises(ValueError, match="goal .* inside a wall"):
        convex.plan(free, wall)
    holes = Maze.named("holes")
    g = planners.build("convex", holes)
    hole = holes.cell_to_world(np.argwhere(holes.holes)[0])
    with pytest.raises(ValueError, match="goal .* inside a hole"):
        g.plan(holes.cell_to_world(holes.start), hole)
    with pytest.raises(ValueError, match="start"):
        convex.plan((np.nan, 0.0), free)


def test_start_in_the_clearance_band_is_accepted(classic, convex):
    # the corner of the start cell is free floor but too close to the walls for the centre
    r, c = classic.start
    corner = classic.cell_to_world((r, c)) + np.array([-0.009, 0.009])
    assert not convex.cspace.is_free(corner)
    path = convex.plan(corner, classic.cell_to_world(classic.goal))
    np.testing.assert_allclose(path[0], corner)
    assert convex.cspace.is_free(path[1])


def test_no_path_between_walled_off_rooms(two_rooms):
    for name in [n for n in planners.available() if n != "course"]:
        g = planners.build(name, two_rooms, samples=200) if name == "prm" else planners.build(
            name, two_rooms)
        left, right = two_rooms.cell_to_world((2, 2)), two_rooms.cell_to_world((2, 6))
        with pytest.raises(NoPath):
            g.plan(left, right)
        g.plan(left, two_rooms.cell_to_world((1, 1)))  # inside one room: fine


def test_json_round_trip(tmp_path, classic):
    for name in ("curiosity", "attraction", "astar"):
        g = planners.build(name, classic)
        back = WaypointGraph.load(g.save(tmp_path / f"{name}.json"))
        np.testing.assert_array_equal(back.nodes, g.nodes)
        np.testing.assert_array_equal(back.edges, g.edges)
        assert back.kinds == g.kinds and back.name == g.name and back.fovea == g.fovea
        assert back.stats.keys() == g.stats.keys()
        assert len(back.regions) == len(g.regions)
        s, t = classic.cell_to_world(classic.start), classic.cell_to_world(classic.goal)
        np.testing.assert_allclose(back.plan(s, t), g.plan(s, t))


def test_load_refuses_other_files(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text('{"nodes": []}')
    with pytest.raises(ValueError, match="x.json"):
        WaypointGraph.load(bad)
    bad.write_text("not json")
    with pytest.raises(ValueError, match="unreadable"):
        WaypointGraph.load(bad)


def test_a_graph_knows_the_maze_it_was_built_on(tmp_path, classic, convex):
    convex.check_maze(classic)
    convex.check_maze(classic.with_start_goal((1, 2), (1, 4)))  # other ends, same board
    convex.save(tmp_path / "g.json")
    WaypointGraph.load(tmp_path / "g.json").check_maze(classic)  # also after a round trip
    with pytest.raises(ValueError, match=r"built on 'classic' \(0.28 x 0.3 m, geometry \w+\), "
                                         r"not on 'open' \(0.28 x 0.28 m"):
        convex.check_maze(Maze.named("open"))
    moved = Maze(classic.walls[:, ::-1], None, None, None, classic.cell_size, "classic")
    with pytest.raises(ValueError, match="its plans would cross this maze's walls"):
        convex.check_maze(moved)  # same name and size, other walls
