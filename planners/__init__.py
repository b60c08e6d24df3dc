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
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from maze.layout import Maze, load_maze
from maze.numbers import plain
from planners.astar import build_astar
from planners.cspace import DEFAULT_CLEARANCE, CSpace
from planners.curiosity import build_curiosity
from planners.evaluate import evaluate as _evaluate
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


def build(name: str, maze: Maze | str | os.PathLike, clearance: float = DEFAULT_CLEARANCE,
          seed: int | None = 0, rng: np.random.Generator | None = None, px_per_cell: int = 10,
          **params) -> WaypointGraph:
    """Build planner ``name``'s waypoint graph of ``maze``.

    Args:
        name: one of :func:`available`.
        maze: the layout: a :class:`maze.Maze`, a built-in name or a layout file path (as
            ``gym.make("Labyrinth-v0", maze=...)`` takes it).
        clearance: metres the ball centre keeps from walls and holes (positive, finite).
        seed: seed of the planner's generator (used unless ``rng`` is given); an integer or None.
        rng: an explicit generator.
        px_per_cell: C-space raster resolution (pixels per maze cell), 1 to 100.
        **params: the planner's parameters (see :func:`params_of`).

    Raises:
        ValueError: unknown planner (listing the known ones), unknown parameter, a value out of
            range or of the wrong kind (naming it), or an unknown layout name or bad file.
        TypeError: ``maze``, ``seed`` or ``rng`` of the wrong type (naming the argument).
    """
    if not isinstance(name, str):
        raise TypeError(f"planners.build: name must be a planner name (str), got {name!r}; "
                        f"known: {', '.join(available())}")
    entry = _entry(name)
    known = params_of(name)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"planner {name!r} has no parameter(s) {unknown}; it takes: "
                         f"{', '.join(known) or 'none'}")
    for key, value in params.items():
        _check_param(name, key, value, known[key], entry.ranges.get(key))
    maze = _as_maze(maze)
    if isinstance(clearance, bool) or not isinstance(clearance, int | float | np.number) or \
            not math.isfinite(clearance) or clearance <= 0:
        raise ValueError(f"planners.build: clearance must be a positive number of metres (the "
                         f"ball radius plus a margin, default {DEFAULT_CLEARANCE}), got "
                         f"{_show(clearance)}")
    if isinstance(px_per_cell, bool) or not isinstance(px_per_cell, int | np.integer) or \
            not 1 <= px_per_cell <= _MAX_PX_PER_CELL:
        raise ValueError(f"planners.build: px_per_cell must be an integer in [1, "
                         f"{_MAX_PX_PER_CELL}], got {_show(px_per_cell)}")
    pixels = maze.shape[0] * maze.shape[1] * int(px_per_cell) ** 2
    if pixels > _MAX_PIXELS:
        raise ValueError(f"planners.build: px_per_cell={px_per_cell} makes a raster of {pixels} "
                         f"pixels for the {maze.shape[0]}x{maze.shape[1]} layout (at most "
                         f"{_MAX_PIXELS}); use a smaller px_per_cell")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(f"planners.build: rng must be a numpy Generator or None, got {rng!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise TypeError(f"planners.build: seed must be a non-negative integer or None, got "
                        f"{_show(seed)}")
    gen = rng if rng is not None else np.random.default_rng(seed)
    t0 = time.perf_counter()
    cspace = CSpace(maze, float(clearance), int(px_per_cell))
    graph = entry.fn(cspace, gen, **entry.fixed, **params)
    graph.stats["build_time_s"] = time.perf_counter() - t0
    graph.stats["params"] = {**known, **params}
    return graph


_MAX_PX_PER_CELL = 100
_MAX_PIXELS = 10_000_000  # a C-space raster beyond this takes gigabytes of memory and minutes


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
