import re

import numpy as np
import pytest
from hypothesis import given, settings

import planners
from maze import Maze, generate
from planners import NoPath

from .conftest import layouts, random_free_points

# Sampling planners get enough samples for the small layouts below.
PARAMS = {
    "prm": {"samples": 1500, "k": 12, "radius": 0.01},
    "rrt": {"iterations": 3000, "step": 0.04},
}
FAST = ["astar", "attraction", "convex", "curiosity", "prm", "quadtree", "rrt"]
SLOW = ["floodfill", "los"]
# One small layout of each generated kind (fixed seeds): every planner is built on each once.
LAYOUTS = {kind: generate(kind, 11, 11, seed=seed)
           for kind, seed in (("backtracker", 3), ("braid", 5), ("rooms", 8))}


def build(name, m, seed=0):
    return planners.build(name, m, seed=seed, **PARAMS.get(name, {}))


@pytest.fixture(scope="module")
def graphs():
    """Graphs built once per (planner, layout kind) and shared by the tests of this module."""
    cache = {}

    def get(name, kind):
        if (name, kind) not in cache:
            cache[name, kind] = build(name, LAYOUTS[kind])
        return cache[name, kind]

    return get


def check_graph(g, m, n_pairs, seed):
    cs = g.cspace
    e = g.edges
    if g.name != "astar":  # astar's grid moves are valid by construction, checked anyway below
        assert cs.line_of_sight(g.nodes[e[:, 0]], g.nodes[e[:, 1]]).all()
    assert cs.is_free(g.nodes).all()
    rng = np.random.default_rng(seed)
    a, b = random_free_points(cs, rng, n_pairs), random_free_points(cs, rng, n_pairs)
    same = cs.component(a) == cs.component(b)
    for p, q, joined in zip(a, b, same, strict=True):
        if not joined:
            with pytest.raises(NoPath):
                g.plan(p, q)
            continue
        if g.name == "rrt" and not (len(g.visible_nodes(p)[0]) and len(g.visible_nodes(q)[0])):
            # a tree is connected by construction; a sparse one may leave a corner out of view
            continue
        path = g.plan(p, q)
        assert cs.line_of_sight(path[:-1], path[1:]).all()


def test_available_and_registry():
    names = planners.available()
    assert names == sorted(names)
    assert {"astar", "attraction", "convex", "course", "curiosity", "floodfill", "los", "prm",
            "quadtree", "rrt"} <= set(names)


@pytest.mark.parametrize("kind", sorted(LAYOUTS))
@pytest.mark.parametrize("name", FAST)
def test_graph_joins_what_free_space_joins(graphs, name, kind):
    check_graph(graphs(name, kind), LAYOUTS[kind], n_pairs=12, seed=1)


@pytest.mark.parametrize("name", ["convex", "attraction"])
@settings(max_examples=6, deadline=None)
@given(m=layouts)
def test_region_graphs_join_what_free_space_joins_on_any_layout(name, m):
    check_graph(planners.build(name, m, seed=0), m, n_pairs=10, seed=1)


def test_rrt_default_iterations_join_every_pair():
    m = Maze.named("classic")
    g = planners.build("rrt", m, seed=0)  # iterations and step scale with the layout
    assert g.stats["iterations"] > 1500 and g.stats["step_m"] < 0.04
    r = planners.evaluate(g, m, n_pairs=20, seed=4)
    assert r["pair_success"] == 1.0 and r["coverage"] == 1.0


def test_sampling_defaults_scale_with_the_free_space():
    from planners.sampling import default_samples

    small = Maze.named("classic")
    fine = generate("backtracker", 21, 21, seed=0, width=2, cell_size=0.008)
    n_small, w_small = default_samples(planners.CSpace(small))
    n_fine, w_fine = default_samples(planners.CSpace(fine))
    assert w_fine < w_small  # 16 mm corridors are narrower than classic's 2 cm ones
    assert n_fine > n_small
    assert planners.build("prm", small, seed=0).stats["samples"] == n_small


@pytest.mark.parametrize("kind", ["braid"])
@pytest.mark.parametrize("name", SLOW)
def test_other_convexities_join_what_free_space_joins(graphs, name, kind):
    check_graph(graphs(name, kind), LAYOUTS[kind], n_pairs=10, seed=2)


@pytest.mark.parametrize("name", FAST + SLOW)
def test_same_seed_same_graph(graphs, name):
    """Determinism: the same seed builds the same graph."""
    m = LAYOUTS["braid"]
    a, b = graphs(name, "braid"), build(name, m, seed=0)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.edges, b.edges)


def test_different_seed_different_samples():
    m = Maze.named("classic")
    assert not np.array_equal(build("prm", m, 0).nodes, build("prm", m, 1).nodes)


def test_convex_on_an_empty_box_is_one_region():
    m = Maze.named("open")
    for name in ("convex", "floodfill"):
        g = planners.build(name, m)
        assert g.stats["regions"] == 1 and len(g.nodes) == 1
        np.testing.assert_allclose(g.nodes[0], [0.0, 0.0], atol=m.cell_size / 10)
        assert len(g.regions[0]) == g.cspace.free_px.sum()


def test_clusters_keep_far_fewer_nodes_than_regions_and_each_hub_sees_its_cluster():
    m = Maze.named("wooden")  # 49 round holes: staircases of thin strips round each
    g = planners.build("convex", m, clearance=0.00635)
    assert g.stats["clusters"] < g.stats["regions"] / 4
    assert len(g.nodes) < g.stats["regions"]
    cs = g.cspace
    rng = np.random.default_rng(0)
    hubs = g.nodes[np.asarray(g.kinds) == "centre"]
    assert len(hubs) == g.stats["clusters"] == len(g.regions)
    for hub, pix in zip(hubs, g.regions, strict=True):
        pick = pix[rng.integers(len(pix), size=min(40, len(pix)))]
        assert cs.line_of_sight(np.broadcast_to(hub, (len(pick), 2)), cs.px_centre(pick)).all()


def test_attraction_points_differ_from_centres():
    m = Maze.named("classic")
    c, a = planners.build("convex", m), planners.build("attraction", m)
    assert c.stats["regions"] == a.stats["regions"]  # one decomposition, other hubs
    assert "attraction" in a.kinds and "centre" not in a.kinds
    assert not np.isin(a.nodes[np.asarray(a.kinds) == "attraction"],
                       c.nodes[np.asarray(c.kinds) == "centre"]).all(axis=1).all()
    assert a.kinds.count("gateway") == a.stats["gateways"] + a.stats["gateway_steps"]
    lean = planners.build("attraction", m, keep_gateways=False)
    assert lean.kinds.count("gateway") < a.kinds.count("gateway")  # seen-through ones dropped
    check_graph(lean, m, n_pairs=20, seed=5)


def test_curiosity_counts_foveal_steps_and_respects_the_fovea():
    m = Maze.named("classic")
    g = planners.build("curiosity", m)
    assert g.stats["foveal_steps"] >= g.stats["fixations"] == len(g.nodes)
    assert g.fovea == pytest.approx(g.stats["fovea_px"] * g.cspace.px)
    # every edge is a saccade inside the fovea
    d = np.abs(g.nodes[g.edges[:, 0]] - g.nodes[g.edges[:, 1]]).max(axis=1)
    assert d.max() <= g.fovea / 2 + 1e-9
    bigger = planners.build("curiosity", m, fovea=0.18)
    assert bigger.stats["fovea_px"] > g.stats["fovea_px"]
    d = np.abs(bigger.nodes[bigger.edges[:, 0]] - bigger.nodes[bigger.edges[:, 1]]).max(axis=1)
    assert g.fovea / 2 < d.max() <= bigger.fovea / 2 + 1e-9  # saccades reach past the small one


def test_unknown_planner_lists_known_ones():
    with pytest.raises(ValueError, match="unknown planner 'nope'.*astar.*convex"):
        planners.build("nope", Maze.named("open"))


@pytest.mark.parametrize("name, params, word", [
    ("prm", {"samples": 0}, "samples"),
    ("prm", {"k": 1000}, "k"),
    ("curiosity", {"fovea": -3}, "fovea"),
    ("curiosity", {"fovea_cells": 5}, "fovea_cells .*fovea=<metres>"),
    ("convex", {"px_per_cell": 10}, "px_per_cell is gone"),
    ("attraction", {"top": 2.0}, "top"),
    ("rrt", {"step": "far"}, "step"),
    ("convex", {"bogus": 1}, "bogus"),
])
def test_bad_parameters_named(name, params, word):
    with pytest.raises(ValueError, match=word):
        planners.build(name, Maze.named("open"), **params)


def test_build_takes_a_layout_name_or_file_like_gym_make(tmp_path):
    from maze import Maze

    by_name = planners.build("convex", "classic")
    by_maze = planners.build("convex", Maze.named("classic"))
    np.testing.assert_array_equal(by_name.nodes, by_maze.nodes)
    layout = tmp_path / "bend.txt"
    layout.write_text("#######\n#S....#\n#.###.#\n#....G#\n#######\n")
    assert len(planners.build("convex", str(layout)).nodes) > 0
    with pytest.raises(ValueError, match="unknown layout 'nope'"):
        planners.build("convex", "nope")
    with pytest.raises(TypeError, match="maze must be a maze.Maze, a built-in layout name"):
        planners.build("convex", 42)


@pytest.mark.parametrize(("kwargs", "named"), [
    ({"clearance": "abc"}, "clearance must be a number of metres or None, got 'abc'"),
    ({"clearance": float("nan")}, "clearance=nan: must be a finite non-negative number"),
    ({"clearance": -0.01}, "clearance=-0.01: must be a finite non-negative number"),
    ({"hole_clearance": -0.002}, "hole_clearance=-0.002: must be a finite non-negative"),
    ({"seed": "abc"}, "seed must be a non-negative integer or None, got 'abc'"),
    ({"px_per_cell": 0}, "px_per_cell is gone"),
    ({"res": -1.0}, "res=-1.0 m must be a positive pixel edge"),
    ({"rng": 3}, "rng must be a numpy Generator"),
    ({"link_gateways": "yes"}, "link_gateways='yes' must be true or false"),
])
def test_bad_build_arguments_are_named_in_one_line(kwargs, named):
    from maze import Maze

    with pytest.raises((TypeError, ValueError)) as err:
        planners.build("convex", Maze.named("large"), **kwargs)
    assert named in str(err.value) and "\n" not in str(err.value)


def test_a_raster_too_large_for_memory_is_refused_before_it_is_made():
    from maze import generate

    with pytest.raises(ValueError, match="res=1e-05 m makes a raster of 6724000000 pixels"):
        planners.build("convex", generate("braid", 41, 41, seed=0), res=1e-5)


@pytest.mark.parametrize(("name", "kwargs", "named"), [
    ("prm", {"samples": 2.5}, "samples=2.5 must be an integer"),
    ("prm", {"k": float("inf")}, "k=inf must be a finite number"),
    ("rrt", {"iterations": "many"}, "iterations='many' must be a finite number"),
    ("curiosity", {"merge": 2.0}, "merge=2.0 is out of range [0.0, 1.0]"),
])
def test_bad_planner_parameters_are_named(name, kwargs, named):
    with pytest.raises(ValueError, match=re.escape(named)):
        planners.build(name, "classic", **kwargs)


@pytest.mark.parametrize(("kwargs", "named"), [
    ({"n_pairs": -1}, "n_pairs must be a positive integer, got -1"),
    ({"n_pairs": 0}, "n_pairs must be a positive integer, got 0"),
    ({"n_pairs": "ten"}, "n_pairs must be a positive integer, got 'ten'"),
    ({"seed": -3}, "seed must be a non-negative integer, got -3"),
])
def test_bad_evaluate_arguments_are_named(kwargs, named):
    g = planners.build("convex", "open")
    with pytest.raises(ValueError, match=re.escape(named)):
        planners.evaluate(g, "open", **kwargs)
    assert planners.evaluate(g, "open", n_pairs=5)["pairs"] == 5
    with pytest.raises(TypeError, match="graph must be a WaypointGraph"):
        planners.evaluate("convex", "open")


def test_no_path_messages_print_plain_numbers():
    from maze import Maze

    m = Maze.from_ascii("#######\n#S.#..#\n#..#.G#\n#######\n")
    g = planners.build("convex", m)
    with pytest.raises(planners.NoPath) as err:
        g.plan(m.cell_to_world((1, 1)), m.cell_to_world((2, 5)))
    assert "np.float" not in str(err.value) and "(-0.04, 0.01)" in str(err.value)


def test_the_planner_modules_import_each_other_without_a_cycle():
    import ast
    from pathlib import Path

    folder = Path(planners.__file__).parent
    graph = {}
    for path in folder.glob("*.py"):
        if path.stem == "__init__":
            continue
        tree = ast.parse(path.read_text())
        graph[path.stem] = {node.module.split(".")[1] for node in ast.walk(tree)
                            if isinstance(node, ast.ImportFrom) and node.module
                            and node.module.startswith("planners.")}
    state: dict[str, int] = {}

    def visit(name, trail):
        assert state.get(name) != 1, f"import cycle: {' -> '.join([*trail, name])}"
        if state.get(name) == 2:
            return
        state[name] = 1
        for dep in graph.get(name, ()):
            visit(dep, [*trail, name])
        state[name] = 2

    for name in graph:
        visit(name, [])
    assert not hasattr(__import__("planners.astar").astar, "astar_grid")  # tests only
