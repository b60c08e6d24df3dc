"""The high level: occupancy map -> WaypointGraph -> plan.

Planners are pure functions of a layout (no physics, no drawing, no printing)::

    import planners
    planners.available()                       # ['astar', 'attraction', 'convex', ...]
    g = planners.build("convex", maze, clearance=0.00735, hole_clearance=0.001, seed=0)
    path = g.plan(start_xy, goal_xy)           # (K, 2) world metres; raises planners.NoPath
    planners.evaluate(g, maze)                 # dict of graph-quality metrics
    prof = planners.speed_profile(path, max_accel=0.6, max_speed=0.4)   # speeds along it

Every planner is registered as ``fn(cspace, rng, **params) -> WaypointGraph`` together with the
ranges its parameters accept; :func:`build` checks names and values before building.
"""

from __future__ import annotations

import inspect
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from maze.geometry import DEFAULT_HOLE_CLEARANCE
from maze.layout import Maze, load_maze
from maze.numbers import plain
from planners.astar import build_astar
from planners.course import CourseViolation, build_course, check_course
from planners.cspace import DEFAULT_CLEARANCE, CSpace
from planners.curiosity import build_curiosity
from planners.evaluate import evaluate as _evaluate
from planners.graph import NoPath, WaypointGraph
from planners.profile import SpeedProfile, max_accel_for_tilt, speed_profile
from planners.quadtree import build_quadtree
from planners.regions import build_attraction, build_regions
from planners.sampling import build_prm, build_rrt

logger = logging.getLogger(__name__)

__all__ = ["DEFAULT_CLEARANCE", "DEFAULT_HOLE_CLEARANCE", "CSpace", "CourseViolation", "NoPath",
           "SpeedProfile", "WaypointGraph", "available", "build", "check_course", "evaluate",
           "max_accel_for_tilt", "register", "speed_profile"]


@dataclass(frozen=True)
class _Entry:
    fn: Callable
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)


_REGISTRY: dict[str, _Entry] = {}


def register(name: str, fn: Callable, ranges: dict[str, tuple[float, float]] | None = None,
             fixed: dict | None = None) -> None:
    """Add a planner ``fn(cspace, rng, **params) -> WaypointGraph``.

    Args:
        name: the planner's name.
        fn: the builder.
        ranges: ``{param: (low, high)}`` inclusive bounds of numeric parameters.
        fixed: parameters always passed (not settable by users).
    """
    _REGISTRY[name] = _Entry(fn, dict(ranges or {}), dict(fixed or {}))


def evaluate(graph: WaypointGraph, maze: Maze | str | os.PathLike, n_pairs: int = 200,
             seed: int = 0, reference=None) -> dict:
    """Quality of a waypoint graph on its layout (:func:`planners.evaluate.evaluate`).

    ``maze`` may also be a built-in layout name or a layout file path.

    Raises:
        ValueError: ``n_pairs`` not a positive integer, ``seed`` not a non-negative integer,
            or a graph built on another layout (each naming the argument).
        TypeError: ``graph`` is not a WaypointGraph, or ``maze`` of the wrong type.
    """
    if not isinstance(graph, WaypointGraph):
        raise TypeError(f"planners.evaluate: graph must be a WaypointGraph (planners.build), "
                        f"got {type(graph).__name__}")
    if isinstance(n_pairs, bool) or not isinstance(n_pairs, int | np.integer) or n_pairs < 1:
        raise ValueError(f"planners.evaluate: n_pairs must be a positive integer, got "
                         f"{_show(n_pairs)}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"planners.evaluate: seed must be a non-negative integer, got "
                         f"{_show(seed)}")
    return _evaluate(graph, _as_maze(maze), n_pairs=int(n_pairs), seed=int(seed),
                     reference=reference)


register("astar", build_astar)
register("convex", build_regions, fixed={"grower": "rectangle", "name": "convex"})
register("floodfill", build_regions, fixed={"grower": "flood", "name": "floodfill"})
register("los", build_regions, fixed={"grower": "los", "name": "los"})
register("attraction", build_attraction, {"blur": (1e-4, 1.0), "top": (0.01, 1.0)})
register("curiosity", build_curiosity,
         {"fovea": (1e-3, 2.0), "merge": (0.0, 1.0), "min_pocket": (0.0, 1e-2)})
register("prm", build_prm, {"samples": (2, 200_000), "k": (1, 100), "radius": (0.0, 2.0)})
register("rrt", build_rrt, {"iterations": (1, 200_000), "step": (1e-4, 2.0)})
register("quadtree", build_quadtree, {"min_size": (0.0, 1.0)})
register("course", build_course)

# Parameters that were counted in grid cells (or pixels) and are now metres: the old name is
# refused with the new one, so that a config written for 2 cm cells cannot silently change
# meaning on a 1 mm grid or a metric board.
RENAMED = {"blur_cells": "blur", "fovea_cells": "fovea", "radius_cells": "radius",
           "step_cells": "step", "min_pocket_px": "min_pocket", "min_px": "min_size"}


def available() -> list[str]:
    """Sorted names of the registered planners."""
    return sorted(_REGISTRY)


def params_of(name: str) -> dict:
    """Default parameters of a planner (what ``configs/planner/<name>.yaml`` may set)."""
    entry = _entry(name)
    sig = inspect.signature(entry.fn)
    return {k: p.default for k, p in list(sig.parameters.items())[2:] if k not in entry.fixed}


def _entry(name: str) -> _Entry:
    if name not in _REGISTRY:
        raise ValueError(f"unknown planner {name!r}; known planners: {', '.join(available())}")
    return _REGISTRY[name]


def build(name: str, maze: Maze | str | os.PathLike, clearance: float | None = None,
          hole_clearance: float | None = None, seed: int | None = 0,
          rng: np.random.Generator | None = None, res: float | None = None,
          cspace: CSpace | None = None, **params) -> WaypointGraph:
    """Build planner ``name``'s waypoint graph of ``maze``.

    Args:
        name: one of :func:`available`.
        maze: the layout (grid or metric board): a :class:`maze.Maze`, a built-in name or a
            layout file path (as ``gym.make("Labyrinth-v0", maze=...)`` takes it).
        clearance: metres the ball centre keeps from walls and the board's frame; None for the
            steel ball's radius + 1 mm (:func:`maze.geometry.default_clearance`).
        hole_clearance: metres the ball centre keeps outside every hole's edge; None for
            :data:`maze.geometry.DEFAULT_HOLE_CLEARANCE` (1 mm).
        seed: seed of the planner's generator (used unless ``rng`` is given).
        rng: an explicit generator.
        res: pixel edge of the working raster, metres; None derives it from the clearances and
            the layout (:func:`planners.cspace.resolution`).
        cspace: a C-space of ``maze`` built before (its clearances are used; to share it).
        **params: the planner's parameters (see :func:`params_of`), lengths in metres.

    Every node keeps both clearances and every edge is checked with the exact engine (edges the
    engine refuses are removed and counted in ``stats["edges_removed"]``); :meth:`WaypointGraph.
    plan` checks the paths it returns again.

    Raises:
        ValueError: unknown planner (listing the known ones), unknown parameter, a value out of
            range, a parameter renamed to metres (naming the new one), or clearances that are
            negative, NaN or leave no free space (naming the value), or an unknown layout.
        TypeError: ``maze``, ``seed`` or ``rng`` of the wrong type (naming the argument).
    """
    if not isinstance(name, str):
        raise TypeError(f"planners.build: name must be a planner name (str), got {name!r}; "
                        f"known: {', '.join(available())}")
    entry = _entry(name)
    known = params_of(name)
    if "px_per_cell" in params:
        raise ValueError("px_per_cell is gone: the working raster's resolution follows the "
                         "clearances and the layout; pass res=<metres> to force one")
    renamed = sorted(k for k in params if k in RENAMED)
    if renamed:
        k = renamed[0]
        raise ValueError(f"planner {name!r}: {k} counted grid cells or pixels; give "
                         f"{RENAMED[k]}=<metres> instead (2 cm cells: {k}=1.5 is "
                         f"{RENAMED[k]}=0.03)")
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"planner {name!r} has no parameter(s) {unknown}; it takes: "
                         f"{', '.join(known) or 'none'}")
    for key, value in params.items():
        _check_param(name, key, value, known[key], entry.ranges.get(key))
    maze = _as_maze(maze)
    for what, value in (("clearance", clearance), ("hole_clearance", hole_clearance),
                        ("res", res)):
        if value is not None and (isinstance(value, bool) or not isinstance(
                value, int | float | np.number)):
            raise ValueError(f"planners.build: {what} must be a number of metres or None, got "
                             f"{_show(value)}")
    if res is not None and not (math.isfinite(res) and 0 < res <= min(maze.size_m) / 8):
        raise ValueError(f"planners.build: res={_show(res)} m must be a positive pixel edge of at "
                         f"most an eighth of the board's smaller side "
                         f"({plain(min(maze.size_m) / 8)} m), or None to derive it")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(f"planners.build: rng must be a numpy Generator or None, got {rng!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise TypeError(f"planners.build: seed must be a non-negative integer or None, got "
                        f"{_show(seed)}")
    gen = rng if rng is not None else np.random.default_rng(seed)
    t0 = time.perf_counter()
    if cspace is None:
        cspace = CSpace(maze, clearance, hole_clearance, res)
    elif cspace.maze is not maze:
        raise ValueError(f"cspace was built on {cspace.maze.name!r}, not on {maze.name!r}")
    t_cs = time.perf_counter() - t0
    graph = entry.fn(cspace, gen, **entry.fixed, **params)
    _check_graph(graph)
    graph.stats["build_time_s"] = time.perf_counter() - t0
    graph.stats["cspace_time_s"] = t_cs
    graph.stats["res_m"] = cspace.res
    graph.stats["params"] = {**known, **params}
    return graph


def _show(value) -> str:
    """A value for a message: numbers plain, anything else as repr."""
    return plain(value) if isinstance(value, int | float | np.number) else repr(value)


def _as_maze(maze) -> Maze:
    """A Maze from a Maze, a built-in layout name or a layout file path."""
    if isinstance(maze, Maze):
        return maze
    if isinstance(maze, str | os.PathLike):
        return load_maze(maze)
    raise TypeError(f"planners: maze must be a maze.Maze, a built-in layout name or a layout "
                    f"file path, got {type(maze).__name__} {maze!r}")


def _check_param(name: str, key: str, value, default, bounds) -> None:
    """A planner parameter of the kind of its default and within its range."""
    if value is None and default is None:
        return
    where = f"planner {name!r}: {key}={_show(value)}"
    if isinstance(default, bool):
        if not isinstance(value, bool | np.bool_):
            raise ValueError(f"{where} must be true or false")
        return
    numeric = isinstance(value, int | float | np.number) and not isinstance(value, bool | np.bool_)
    if isinstance(default, int | float) or default is None and bounds is not None:
        if not numeric or not math.isfinite(value):
            raise ValueError(f"{where} must be a finite number")
        if isinstance(default, int) and not float(value).is_integer():
            raise ValueError(f"{where} must be an integer")
    if bounds is not None:
        lo, hi = bounds
        if not lo <= value <= hi:
            raise ValueError(f"{where} is out of range [{lo}, {hi}]")


def _check_graph(graph: WaypointGraph) -> None:
    """Every node keeps the clearances (exact); every edge is checked with the exact engine
    unless its planner checked it already or built it between 8-neighbouring free pixels (clear
    by construction, see :mod:`planners.cspace`); refused edges are removed."""
    cs = graph.cspace
    if len(graph.nodes):
        bad = ~cs.is_free(graph.nodes)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise RuntimeError(f"{graph.name}: node {i} at {plain(graph.nodes[i])} does not keep "
                               f"the clearances ({int(bad.sum())} such nodes)")
    if graph.stats.get("edges_checked") or not len(graph.edges):
        return
    e = graph.edges
    ok = cs.line_of_sight(graph.nodes[e[:, 0]], graph.nodes[e[:, 1]])
    if not ok.all():
        logger.warning("%s graph: %d of %d edges refused by the exact engine were removed",
                       graph.name, int((~ok).sum()), len(ok))
        graph.edges = e[ok]
        graph.stats["edges_removed"] = int((~ok).sum())
