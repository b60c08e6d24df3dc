"""The high level: occupancy map -> WaypointGraph -> plan.

Planners are pure functions of a layout (no physics, no drawing, no printing)::

    import planners
    planners.available()                       # ['astar', 'attraction', 'convex', ...]
    g = planners.build("convex", maze, clearance=0.00735, seed=0)
    path = g.plan(start_xy, goal_xy)           # (K, 2) world metres; raises planners.NoPath
    planners.evaluate(g, maze)                 # dict of graph-quality metrics

Every planner is registered as ``fn(cspace, rng, **params) -> WaypointGraph`` together with the
ranges its parameters accept; :func:`build` checks names and values before building.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from maze.layout import Maze
from planners.astar import build_astar
from planners.cspace import DEFAULT_CLEARANCE, CSpace
from planners.curiosity import build_curiosity
from planners.evaluate import evaluate
from planners.graph import NoPath, WaypointGraph
from planners.quadtree import build_quadtree
from planners.regions import build_attraction, build_regions
from planners.sampling import build_prm, build_rrt

__all__ = ["CSpace", "NoPath", "WaypointGraph", "available", "build", "evaluate", "register"]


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


register("astar", build_astar)
register("convex", build_regions, fixed={"grower": "rectangle", "name": "convex"})
register("floodfill", build_regions, fixed={"grower": "flood", "name": "floodfill"})
register("los", build_regions, fixed={"grower": "los", "name": "los"})
register("attraction", build_attraction, {"blur_cells": (0.1, 10.0), "top": (0.01, 1.0)})
register("curiosity", build_curiosity,
         {"fovea_cells": (1.0, 50.0), "merge": (0.0, 1.0), "min_pocket_px": (1, 10_000)})
register("prm", build_prm, {"samples": (2, 200_000), "k": (1, 100), "radius_cells": (0.0, 100.0)})
register("rrt", build_rrt, {"iterations": (1, 200_000), "step_cells": (0.1, 100.0)})
register("quadtree", build_quadtree, {"min_px": (1, 64)})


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


def build(name: str, maze: Maze, clearance: float = DEFAULT_CLEARANCE, seed: int | None = 0,
          rng: np.random.Generator | None = None, px_per_cell: int = 10,
          **params) -> WaypointGraph:
    """Build planner ``name``'s waypoint graph of ``maze``.

    Args:
        name: one of :func:`available`.
        maze: the layout.
        clearance: metres the ball centre keeps from walls and holes.
        seed: seed of the planner's generator (used unless ``rng`` is given).
        rng: an explicit generator.
        px_per_cell: C-space raster resolution (pixels per maze cell).
        **params: the planner's parameters (see :func:`params_of`).

    Raises:
        ValueError: unknown planner (listing the known ones), unknown parameter or a value
            out of range (naming it).
    """
    entry = _entry(name)
    known = params_of(name)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"planner {name!r} has no parameter(s) {unknown}; it takes: "
                         f"{', '.join(known) or 'none'}")
    for key, value in params.items():
        if key in entry.ranges and value is not None:
            lo, hi = entry.ranges[key]
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    lo <= value <= hi):
                raise ValueError(f"planner {name!r}: {key}={value!r} is out of range "
                                 f"[{lo}, {hi}]")
    gen = rng if rng is not None else np.random.default_rng(seed)
    t0 = time.perf_counter()
    cspace = CSpace(maze, clearance, px_per_cell)
    graph = entry.fn(cspace, gen, **entry.fixed, **params)
    graph.stats["build_time_s"] = time.perf_counter() - t0
    graph.stats["params"] = {**known, **params}
    return graph
