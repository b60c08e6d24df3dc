"""The generalisation suite: named, seeded, versioned layouts to benchmark on, never to tune on.

Planners, controllers and learning are tuned on the built-in layouts; their benchmarks then run on
this suite and report **per family**, so that a number says which kind of board it holds for.
Nothing (no parameter, no threshold, no seed) is chosen by looking at results on the suite.

Families (sizes derived from the steel ball, 12.7 mm; never from a 2 cm cell):

- ``boards``: real-size metric boards (0.2-0.3 m a side) with 20-60 round holes beside a course:
  the built-in ``wooden`` and ``wooden_easy`` and procedurally generated boards
  (:func:`maze.generate.board`).
- ``cells``: the same mazes (one backtracker, one braid lattice of 6 x 6 corridors) drawn at cells
  of 1, 2, 5, 10 and 20 mm with corridors of 1.2, 1.5, 2, 3 and 4 ball diameters and walls of at
  least 4 mm: resolution independence.
- ``mazes``: generated grid mazes of 15 x 15 to 100 x 100 cells of 2 cm (backtracker, braid,
  rooms): long routes, 1-30 m.
- ``rooms``: open rooms joined by doors 1.2-3 ball diameters wide, 2 x 2 to 4 x 4 rooms.

Every layout has a start and a goal in one connected free region of the steel ball, a name unique
in the suite (``family/name``) and ``meta`` with ``suite`` (the version), ``family``, ``kind``,
``seed``, ``cell_size`` (metres; None for metric boards) and ``corridor_d`` (the corridor width in
ball diameters; for a metric board the narrowest width across its course). Layouts are built on
first use and cached; the same call gives identical layouts in every process (only
``np.random.default_rng`` with fixed seeds). A change to any layout bumps :data:`VERSION`.

Usage::

    from maze import suite
    suite.families()                      # ['boards', 'cells', 'mazes', 'rooms']
    suite.describe()                      # {family: one-line description}
    suite.layouts("cells")                # list[Maze]
    suite.layouts(None, quick=True)       # 2-3 layouts per family, for tests and CI
    suite.layout("cells/backtracker-c5mm-w2.0d")

    python -m maze.suite --list               # families, names and sizes
    python -m maze.suite --pictures docs/boards   # docs/boards/wooden.png, wooden_easy.png

This module also measures metric boards (:func:`widths_along`, :func:`passages`,
:func:`board_problems`, :func:`board_figures`): the checks a board of the suite must pass.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from maze.generate import board, carve, generate, lattice_maze, polyline_distance
from maze.geometry import EPS, STEEL_BALL_RADIUS, Geometry
from maze.layout import LayoutError, Maze

VERSION = 2  # bumped whenever a layout of the suite changes

BALL_RADIUS = STEEL_BALL_RADIUS  # m: the suite is sized for the classic steel ball
BALL_DIAMETER = 2.0 * STEEL_BALL_RADIUS  # m
COURSE_WALL_MARGIN = 1e-4  # m: a course keeps the ball radius plus this from walls
COURSE_HOLE_CLEARANCE = 5e-4  # m: a course keeps this outside every hole's edge
HOLE_REACH = 0.03  # m: a hole "beside the route" has its centre within this of the course
MIN_HOLE_GAP = 0.0  # m: least floor between two holes' edges on a sound board (no overlap)
MIN_WALL = 0.004  # m: walls at least this thick (a physics step's travel, PHYSICS.md)
NARROW = (0.0132, 0.0137)  # m: a passage 0.5-1 mm wider than the ball

FAMILIES = {
    "boards": "real-size metric boards (0.2-0.3 m) with 20-60 round holes beside a course: "
              "wooden, wooden_easy and generated boards",
    "cells": "the same mazes drawn at cells of 1-20 mm with corridors of 1.2-4 ball "
             "diameters: resolution independence",
    "mazes": "generated 2 cm grid mazes of 15x15 to 100x100 cells (backtracker, braid, rooms): "
             "long routes of 1-30 m",
    "rooms": "open rooms joined by doors 1.2-3 ball diameters wide, 2x2 to 4x4 rooms",
}

# ---------------------------------------------------------------------------- families
CELL_SIZES_MM = (1, 2, 5, 10, 20)
CORRIDORS_D = (1.2, 1.5, 2.0, 3.0, 4.0)
CELL_LATTICE = 6  # corridors per side of the cells family's mazes (<= 0.4 m boards)
CELL_KINDS = {"backtracker": 0, "braid": 0}  # kind: seed (braid opens the same backtracker)
WIDTH_TOLERANCE = 0.15  # a drawn corridor within 15 % of the target width, or skipped
MIN_CORRIDOR_D = 1.1  # never narrower than this many ball diameters

MAZE_SIZES = (15, 25, 50, 75, 100)
MAZE_KINDS = ("backtracker", "braid", "rooms")
MAZE_SEED = 0

ROOM_GRIDS = (2, 3, 4)  # rooms per side
ROOM_DOORS_D = (1.2, 1.5, 2.0, 3.0)
ROOM_SIDE = 3  # lattice cells per room side
ROOM_CELL = 0.005  # m
ROOM_SEED = 0

BOARD_BUILTINS = ("wooden", "wooden_easy")
BOARD_SIZES = ((0.276, 0.231), (0.2, 0.2), (0.3, 0.3), (0.25, 0.21), (0.3, 0.22), (0.22, 0.28))
BOARD_SEEDS = (1, 2, 3, 4, 5, 6)

QUICK = {
    "boards": ("wooden", "wooden_easy", "gen-s2-200x200mm"),
    "cells": ("backtracker-c1mm-w1.2d", "braid-c5mm-w2.0d", "backtracker-c20mm-w1.5d"),
    "mazes": ("backtracker-15x15", "braid-25x25", "rooms-15x15"),
    "rooms": ("2x2-door1.2d", "3x3-door2.0d"),
}


@dataclass(frozen=True)
class _Spec:
    family: str
    name: str
    build: Callable[[], Maze]


def _meta(family: str, kind: str, seed, cell_size: float | None, corridor_d: float,
          **extra) -> dict:
    return {"suite": VERSION, "family": family, "kind": kind, "seed": seed,
            "cell_size": cell_size, "corridor_d": round(float(corridor_d), 4), **extra}


def corridor_cells(target_d: float, cell: float) -> int | None:
    """The whole number of cells nearest a corridor of ``target_d`` ball diameters, or None when
    it misses the target by more than 15 % or is narrower than 1.1 diameters."""
    target = target_d * BALL_DIAMETER
    n = max(1, round(target / cell))
    real = n * cell
    if abs(real / target - 1.0) > WIDTH_TOLERANCE + 1e-9 or real < MIN_CORRIDOR_D * BALL_DIAMETER:
        return None
    return n


def wall_cells(cell: float) -> int:
    """Wall thickness in cells: the fewest cells of ``cell`` metres that make >= 4 mm."""
    return max(1, math.ceil(MIN_WALL / cell - 1e-9))


@functools.cache
def _lattice(kind: str, n: int, seed: int):
    return carve(kind, n, n, np.random.default_rng(seed))


def _cells_specs() -> list[_Spec]:
    out = []
    for kind, seed in CELL_KINDS.items():
        for cell_mm in CELL_SIZES_MM:
            cell = cell_mm / 1000.0
            for target in CORRIDORS_D:
                width = corridor_cells(target, cell)
                if width is None:
                    continue
                wall = wall_cells(cell)
                name = f"{kind}-c{cell_mm}mm-w{target:.1f}d"

                def build(kind=kind, seed=seed, cell=cell, width=width, wall=wall, name=name,
                          target=target) -> Maze:
                    meta = _meta("cells", kind, seed, cell, width * cell / BALL_DIAMETER,
                                 target_d=target, wall_m=wall * cell, lattice=CELL_LATTICE)
                    return lattice_maze(_lattice(kind, CELL_LATTICE, seed), width, wall, cell,
                                        f"cells/{name}", meta, centred=True)

                out.append(_Spec("cells", name, build))
    return out


def _mazes_specs() -> list[_Spec]:
    out = []
    for kind in MAZE_KINDS:
        for n in MAZE_SIZES:
            name = f"{kind}-{n}x{n}"

            def build(kind=kind, n=n, name=name) -> Maze:
                m = generate(kind, n, n, seed=MAZE_SEED)
                meta = _meta("mazes", kind, MAZE_SEED, m.cell_size, m.cell_size / BALL_DIAMETER,
                             wall_m=m.cell_size, cells=n)
                return Maze(m.walls, m.holes, m.start, m.goal, m.cell_size, f"mazes/{name}",
                            meta)

            out.append(_Spec("mazes", name, build))
    return out


def _rooms_specs() -> list[_Spec]:
    out = []
    for rooms in ROOM_GRIDS:
        for door_d in ROOM_DOORS_D:
            width = corridor_cells(door_d, ROOM_CELL)
            if width is None:
                continue
            name = f"{rooms}x{rooms}-door{door_d:.1f}d"

            def build(rooms=rooms, width=width, door_d=door_d, name=name) -> Maze:
                n = rooms * ROOM_SIDE
                lat = carve("rooms", n, n, np.random.default_rng(ROOM_SEED), room=ROOM_SIDE)
                meta = _meta("rooms", "rooms", ROOM_SEED, ROOM_CELL,
                             width * ROOM_CELL / BALL_DIAMETER, target_d=door_d,
                             wall_m=ROOM_CELL, rooms=rooms)
                return lattice_maze(lat, width, 1, ROOM_CELL, f"rooms/{name}", meta,
                                    centred=True)

            out.append(_Spec("rooms", name, build))
    return out


def _board_meta(m: Maze, kind: str, seed) -> dict:
    g = m.geometry
    _, _, w = widths_along(g, g.course)
    return _meta("boards", kind, seed, None, float(w.min()) / BALL_DIAMETER,
                 holes=len(g.holes), course_m=round(course_length(g.course), 4))


def _boards_specs() -> list[_Spec]:
    out = []
    for builtin in BOARD_BUILTINS:
        def build(builtin=builtin) -> Maze:
            m = Maze.named(builtin)
            # the board's own meta (its plan margins) stays; the suite's entries are added
            return dataclasses.replace(m, name=f"boards/{builtin}",
                                       meta={**m.meta, **_board_meta(m, "builtin", None)})

        out.append(_Spec("boards", builtin, build))
    for seed, (w, h) in zip(BOARD_SEEDS, BOARD_SIZES, strict=True):
        name = f"gen-s{seed}-{round(w * 1000)}x{round(h * 1000)}mm"

        def build(seed=seed, size=(w, h), name=name) -> Maze:
            m = board(seed=seed, size=size, name=f"boards/{name}")
            return dataclasses.replace(m, meta={**m.meta, **_board_meta(m, "generated", seed)})

        out.append(_Spec("boards", name, build))
    return out


@functools.lru_cache(maxsize=1)
def _specs() -> dict[str, _Spec]:
    specs = _boards_specs() + _cells_specs() + _mazes_specs() + _rooms_specs()
    out = {f"{s.family}/{s.name}": s for s in specs}
    if len(out) != len(specs):
        raise AssertionError("duplicate names in the suite")
    for family, quick in QUICK.items():
        missing = [q for q in quick if f"{family}/{q}" not in out]
        if missing:
            raise AssertionError(f"quick layouts {missing} are not in family {family}")
    return out


def families() -> list[str]:
    """The suite's families, sorted."""
    return sorted(FAMILIES)


def describe() -> dict[str, str]:
    """``{family: one-line description}``, sorted by family."""
    return {f: FAMILIES[f] for f in families()}


def names(family: str | None = None, quick: bool = False) -> list[str]:
    """Full names (``family/name``) of a family's layouts (all families for None), in a fixed
    order; ``quick``: only the small subset for tests (2-3 per family)."""
    if family is not None and family not in FAMILIES:
        raise ValueError(f"unknown suite family {family!r}; families: {', '.join(families())}")
    out = []
    for full, spec in _specs().items():
        if family is not None and spec.family != family:
            continue
        if quick and spec.name not in QUICK[spec.family]:
            continue
        out.append(full)
    return out


def layouts(family: str | None = None, quick: bool = False) -> list[Maze]:
    """The layouts of a family (every family for None), built on first use and cached.

    Args:
        family: one of :func:`families`, or None for all.
        quick: only a small subset (2-3 layouts per family) that builds in well under 2 s.

    Returns:
        ``list[Maze]`` in a fixed order; each maze's ``name`` is ``family/name``.
    """
    return [layout(n) for n in names(family, quick)]


def layout(name: str) -> Maze:
    """One layout of the suite by its full name ``family/name`` (see :func:`names`)."""
    specs = _specs()
    if name not in specs:
        family = name.split("/", 1)[0]
        known = names(family) if family in FAMILIES else families()
        raise LayoutError(f"no suite layout {name!r}; known: {', '.join(known[:12])}"
                          + (" ..." if len(known) > 12 else ""))
    return _build(name)


@functools.cache
def _build(name: str) -> Maze:
    return _specs()[name].build()


def clear_cache() -> None:
    """Forget every built layout (the next call rebuilds them from their seeds)."""
    _build.cache_clear()
    _lattice.cache_clear()


# ---------------------------------------------------------------------------- measuring
def course_length(course) -> float:
    """Length of a polyline ``(M, 2)``, metres."""
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(c, axis=0).T).sum())


def ray_distance(g: Geometry, points, directions) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` along unit ``directions`` ``(P, 2)`` to the first
    wall or the frame, metres ``(P,)`` (0 for a point inside a wall). Holes are not walls."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    u = np.asarray(directions, dtype=float).reshape(-1, 2)
    hw, hh = g.half
    with np.errstate(divide="ignore", invalid="ignore"):
        exits = []
        for k, half in ((0, hw), (1, hh)):
            exits.append(np.where(u[:, k] > 0, (half - p[:, k]) / u[:, k],
                                  np.where(u[:, k] < 0, (-half - p[:, k]) / u[:, k], np.inf)))
        best = np.maximum(np.minimum(*exits), 0.0)
        w = g.walls
        if len(w):
            enter, leave = np.full((len(p), len(w)), -np.inf), np.full((len(p), len(w)), np.inf)
            for k in (0, 1):  # the slab test, axis by axis
                pk, uk = p[:, k, None], u[:, k, None]
                lo, hi = w[None, :, k], w[None, :, k + 2]
                t0, t1 = (lo - pk) / uk, (hi - pk) / uk
                inside = (pk >= lo) & (pk <= hi)
                parallel = uk == 0
                enter = np.maximum(enter, np.where(parallel, np.where(inside, -np.inf, np.inf),
                                                   np.minimum(t0, t1)))
                leave = np.minimum(leave, np.where(parallel, np.where(inside, np.inf, -np.inf),
                                                   np.maximum(t0, t1)))
            hit = (enter <= leave) & (leave >= 0)
            best = np.minimum(best, np.where(hit, np.maximum(enter, 0.0), np.inf).min(axis=1))
    return best


def widths_along(g: Geometry, course, step: float = 2.5e-4):
    """The free width across a course, sampled every ``step`` metres along it.

    At each sample the width is the exact distance to the nearest wall (or the frame) on the
    left plus that on the right, along the normal of the course's segment.

    Returns:
        ``(s, xy, width)``: arc length ``(P,)`` metres, points ``(P, 2)``, widths ``(P,)`` m.
    """
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    s_parts, p_parts, n_parts = [], [], []
    s0 = 0.0
    for a, b in zip(c[:-1], c[1:], strict=True):
        d = b - a
        length = float(np.hypot(*d))
        if length == 0.0:
            continue
        k = max(1, math.ceil(length / step))
        t = (np.arange(k) + 0.5) / k
        s_parts.append(s0 + t * length)
        p_parts.append(a + t[:, None] * d)
        n_parts.append(np.repeat([[-d[1] / length, d[0] / length]], k, axis=0))
        s0 += length
    p, n = np.vstack(p_parts), np.vstack(n_parts)
    return np.concatenate(s_parts), p, ray_distance(g, p, n) + ray_distance(g, p, -n)


@dataclass(frozen=True)
class Passage:
    """A stretch of a course where the free width across it lies in a given band.

    Attributes:
        start: arc length where it begins, metres along the course.
        end: arc length where it ends, metres.
        width: the narrowest width across the course in it, metres.
        xy: ``(x, y)`` of the narrowest sample, metres.
    """

    start: float
    end: float
    width: float
    xy: tuple[float, float]


def passages(g: Geometry, course, lo: float = NARROW[0], hi: float = NARROW[1],
             step: float = 2.5e-4) -> list[Passage]:
    """The stretches of ``course`` whose width across (:func:`widths_along`) lies in
    ``[lo, hi]`` metres (default: 0.5-1 mm wider than the steel ball), in course order."""
    s, p, w = widths_along(g, course, step)
    idx = np.flatnonzero((w >= lo - EPS) & (w <= hi + EPS))
    out = []
    if len(idx):
        for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
            j = run[np.argmin(w[run])]
            out.append(Passage(float(s[run[0]]), float(s[run[-1]]), float(w[j]),
                               (float(p[j, 0]), float(p[j, 1]))))
    return out


def placed(m: Maze, xy, ball_radius: float = BALL_RADIUS) -> np.ndarray | None:
    """Where the ball goes for a layout's start or goal ``xy``: the point itself if the ball
    fits there with ``ball_radius + 0.1 mm`` from walls, else the nearest point where it does
    (a grid's cell centre may lie closer to a wall than the ball's radius)."""
    return m.geometry.nearest_fit(xy, ball_radius + COURSE_WALL_MARGIN, 0.0)


def same_region(m: Maze, ball_radius: float = BALL_RADIUS) -> bool:
    """Whether the placed start and goal (:func:`placed`) lie in one connected part of the free
    region of a ball keeping ``ball_radius + 0.1 mm`` from walls
    (:meth:`maze.geometry.Geometry.regions`), each within half a cell's diagonal of its mark."""
    import shapely

    if m.start_xy is None or m.goal_xy is None:
        return False
    reach = 0.0 if m.is_board else m.cell_size * math.sqrt(0.5)
    pts = []
    for xy in (m.start_xy, m.goal_xy):
        p = placed(m, xy, ball_radius)
        if p is None or float(np.hypot(*(p - xy))) > reach + EPS:
            return False
        pts.append(shapely.Point(*p))
    for region in m.geometry.regions(ball_radius + COURSE_WALL_MARGIN, 0.0):
        if region.covers(pts[0]):
            return bool(region.covers(pts[1]))
    return False


def board_problems(m: Maze, ball_radius: float = BALL_RADIUS) -> list[str]:
    """What makes a metric board with a course unsound; empty when it is sound.

    The rules: every course waypoint fits the ball (``ball_radius + 0.1 mm`` from walls, not
    over a hole); every course segment keeps that from walls and 0.5 mm outside every hole's
    edge; the start and goal are the course's ends; they lie in one connected free region
    which covers the whole course (measured with shapely); every hole lies beside the route
    (centre within 30 mm of the course) and overlaps no other hole.
    """
    import shapely

    g = m.geometry
    c = g.course
    if c is None:
        return [f"{m.name}: no course"]
    out = []
    clr = ball_radius + COURSE_WALL_MARGIN
    out += [f"course[{i}] {np.round(c[i] * 1000, 2).tolist()} mm: the ball does not fit"
            for i in np.flatnonzero(~g.fits(c, clr, 0.0))]
    out += [f"course[{i}] -> course[{i + 1}]: not clear of walls by {clr * 1000:.2f} mm or of "
            f"holes by {COURSE_HOLE_CLEARANCE * 1000:.1f} mm"
            for i in np.flatnonzero(~g.segment_clear(c[:-1], c[1:], clr, COURSE_HOLE_CLEARANCE))]
    for what, p, end in (("start", m.start_xy, c[0]), ("goal", m.goal_xy, c[-1])):
        if p is None or not np.allclose(p, end, atol=1e-9):
            out.append(f"the {what} is not the course's {'first' if what == 'start' else 'last'} "
                       f"waypoint")
    line = shapely.LineString(c)
    home = [r for r in g.regions(clr, 0.0) if r.covers(shapely.Point(*c[0]))]
    if not home:
        out.append("the start lies in no free region")
    elif not home[0].covers(shapely.Point(*c[-1])):
        out.append("the start and the goal lie in different free regions")
    elif not home[0].covers(line):
        out.append("the course leaves the start's free region")
    if len(g.holes):
        d = polyline_distance(g.holes[:, :2], c)
        out += [f"holes[{i}] at {np.round(g.holes[i, :2] * 1000, 2).tolist()} mm is "
                f"{d[i] * 1000:.1f} mm from the course (more than {HOLE_REACH * 1000:g})"
                for i in np.flatnonzero(d > HOLE_REACH + EPS)]
        h = g.holes
        gap = (np.hypot(h[:, None, 0] - h[None, :, 0], h[:, None, 1] - h[None, :, 1])
               - h[:, None, 2] - h[None, :, 2])
        i, j = np.nonzero(np.triu(gap < MIN_HOLE_GAP - EPS, 1))
        out += [f"holes[{a}] and holes[{b}] overlap" for a, b in zip(i, j, strict=True)]
    return out


def board_figures(m: Maze) -> dict:
    """The figures of a metric board with a course: counts and sizes (mm), the narrow
    passages (:func:`passages`) and the course's length (m)."""
    g = m.geometry
    w = g.walls
    thick = np.minimum(w[:, 2] - w[:, 0], w[:, 3] - w[:, 1]) if len(w) else np.zeros(0)
    _, _, width = widths_along(g, g.course)
    return {
        "size_mm": [round(v * 1000, 3) for v in g.size],
        "walls": len(w),
        "wall_thickness_mm": [round(float(thick.min()) * 1000, 3),
                              round(float(thick.max()) * 1000, 3)] if len(w) else None,
        "holes": len(g.holes),
        "hole_radius_mm": [round(float(g.holes[:, 2].min()) * 1000, 3),
                           round(float(g.holes[:, 2].max()) * 1000, 3)] if len(g.holes) else None,
        "narrow_passages_mm": [round(p.width * 1000, 3) for p in passages(g, g.course)],
        "narrowest_mm": round(float(width.min()) * 1000, 3),
        "waypoints": len(g.course),
        "course_m": round(course_length(g.course), 4),
    }


# ---------------------------------------------------------------------------- pictures
PICTURES = BOARD_BUILTINS


def write_pictures(out_dir: str | Path, boards: Sequence[str] = PICTURES) -> list[Path]:
    """Draw built-in boards with their course (:func:`maze.render.layout_png`) as
    ``<out_dir>/<name>.png``, the narrow passages (:func:`passages`) marked by gold diamonds;
    returns the files written."""
    from maze.render import layout_png

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in boards:
        m = Maze.named(name)
        f = board_figures(m)
        title = (f"{name}: {f['holes']} holes, course of {f['waypoints']} waypoints, "
                 f"{f['course_m']:.2f} m")
        narrow = [p.xy for p in passages(m.geometry, m.geometry.course)]
        overlays = [{"kind": "points", "data": narrow, "color": "gold", "marker": "D",
                     "size": 40, "zorder": 7}] if narrow else []
        written.append(layout_png(m, out / f"{name}.png", overlays=overlays, title=title))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m maze.suite [--list] [--pictures DIR] [--figures NAME]``."""
    parser = argparse.ArgumentParser(prog="python -m maze.suite", description=__doc__.split(
        "\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list families and layouts")
    parser.add_argument("--pictures", metavar="DIR", help="draw the built-in boards into DIR")
    parser.add_argument("--figures", metavar="NAME", action="append", default=[],
                        help="print a built-in board's figures (holes, passages, course)")
    args = parser.parse_args(argv)
    if not (args.list or args.pictures or args.figures):
        args.list = True
    if args.list:
        for family, text in describe().items():
            mazes = layouts(family)
            sides = [max(m.size_m) for m in mazes]
            print(f"{family}: {len(mazes)} layouts, {min(sides):.3f}-{max(sides):.3f} m a side"
                  f" -- {text}")
            for m in mazes:
                print(f"  {m.name:<34} {m.size_m[0]:.3f} x {m.size_m[1]:.3f} m  "
                      f"corridor {m.meta['corridor_d']:.2f} d")
    for name in args.figures:
        print(name, board_figures(Maze.named(name)))
    if args.pictures:
        for path in write_pictures(args.pictures):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
