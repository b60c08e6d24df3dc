"""The generalisation suite: named, seeded, versioned layouts to benchmark on, never to tune on.

Planners, controllers and learning are tuned on the built-in layouts; their benchmarks then run on
this suite and report **per family**, so that a number says which kind of board it holds for.
Nothing (no parameter, no threshold, no seed) is chosen by looking at results on the suite.

Families (sizes derived from the steel ball, 12.7 mm; never from a 2 cm cell):

- ``boards``: real-size metric boards (0.2-0.3 m a side) with 20-60 round holes beside a course:
  the built-in ``wooden`` and ``wooden_easy`` and procedurally generated boards
  (:func:`maze.generate.board`).
- ``hard``: real-size boards as hard as a competition labyrinth: corridors of 1.3-2.5 ball
  diameters, 35-50 holes of which at least 15 lie just beyond a turn of the course, passages
  that leave 0.2-0.4 mm a side, courses of 1.8-2.2 m and 60-80 waypoints: 8 generated boards
  (:func:`maze.generate.hard_board`), 3 of them held out (``meta["holdout"]``: tune on
  ``layouts("hard", holdout=False)``, report on ``holdout=True``), and the built-in
  ``wooden_hard``.
- ``cells``: the same mazes (one backtracker, one braid lattice of 6 x 6 corridors) drawn at cells
  of 1, 2, 5, 10 and 20 mm with corridors of 1.2, 1.5, 2, 3 and 4 ball diameters and walls of at
  least 4 mm: resolution independence.
- ``mazes``: generated grid mazes of 15 x 15 to 100 x 100 cells of 2 cm (backtracker, braid,
  rooms): long routes, 1-30 m.
- ``rooms``: open rooms joined by doors 1.2-3 ball diameters wide, 2 x 2 to 4 x 4 rooms.

Every layout has a start and a goal in one connected free region of the steel ball, a name unique
in the suite (``family/name``) and ``meta`` with ``suite`` (the version), ``family``, ``kind``,
``seed``, ``cell_size`` (metres; None for metric boards), ``corridor_d`` (the corridor width in
ball diameters; for a metric board the narrowest width across its course) and ``holdout``
(True for the held-out boards of ``hard``, else False). Layouts are built on first use and
cached; the same call gives identical layouts in every process (only ``np.random.default_rng``
with fixed seeds). A change to any layout bumps :data:`VERSION`.

Usage::

    from maze import suite
    suite.families()                      # ['boards', 'cells', 'hard', 'mazes', 'rooms']
    suite.describe()                      # {family: one-line description}
    suite.layouts("cells")                # list[Maze]
    suite.layouts(None, quick=True)       # 2-3 layouts per family, for tests and CI
    suite.layouts("hard", holdout=False)  # the boards to tune on (holdout=True: to report on)
    suite.layout("cells/backtracker-c5mm-w2.0d")

    python -m maze.suite --list               # families, names and sizes
    python -m maze.suite --measure            # the metric boards' figures, one table
    python -m maze.suite --pictures DIR       # a picture of every metric board into DIR

The board measurements (:func:`passages`, ...) live in :mod:`maze.measure`, the checks of a
whole board (:func:`board_problems`, :func:`board_figures`) in :mod:`maze.soundness`; both are
importable from here as before.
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

from maze.generate import board, carve, generate, hard_board, lattice_maze
from maze.layout import LayoutError, Maze
from maze.measure import (  # noqa: F401  (the measurements, importable from the suite as before)
    BALL_DIAMETER,
    BALL_RADIUS,
    COURSE_HOLE_CLEARANCE,
    COURSE_WALL_MARGIN,
    HOLE_REACH,
    MIN_HOLE_GAP,
    MIN_WALL,
    NARROW,
    TIGHT,
    Passage,
    course_length,
    holes_near_turns,
    passages,
    polyline_distance,
    ray_distance,
    segment_widths,
    turn_angles,
    widths_along,
)
from maze.soundness import (  # noqa: F401  (importable from the suite as before)
    board_figures,
    board_problems,
    placed,
    same_region,
)

VERSION = 3  # bumped whenever a layout of the suite changes

FAMILIES = {
    "boards": "real-size metric boards (0.2-0.3 m) with 20-60 round holes beside a course: "
              "wooden, wooden_easy and generated boards",
    "hard": "real-size boards as hard as a competition labyrinth: corridors of 1.3-2.5 ball "
            "diameters, 35-50 holes (15+ just beyond turns), passages of 0.2-0.4 mm a side, "
            "courses of 1.8-2.2 m; 3 held out",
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

HARD_BUILTINS = ("wooden_hard",)
HARD_SIZES = ((0.276, 0.231), (0.25, 0.22), (0.26, 0.25), (0.28, 0.24), (0.3, 0.22),
              (0.24, 0.26), (0.29, 0.26), (0.3, 0.25))
HARD_SEEDS = (1, 2, 3, 4, 5, 6, 7, 8)
HARD_HOLDOUT = (6, 7, 8)  # seeds of the hard boards kept out of all tuning

QUICK = {
    "boards": ("wooden", "wooden_easy", "gen-s2-200x200mm"),
    "hard": ("wooden_hard", "gen-s1-276x231mm"),
    "cells": ("backtracker-c1mm-w1.2d", "braid-c5mm-w2.0d", "backtracker-c20mm-w1.5d"),
    "mazes": ("backtracker-15x15", "braid-25x25", "rooms-15x15"),
    "rooms": ("2x2-door1.2d", "3x3-door2.0d"),
}


@dataclass(frozen=True)
class _Spec:
    family: str
    name: str
    build: Callable[[], Maze]
    holdout: bool = False


def _meta(family: str, kind: str, seed, cell_size: float | None, corridor_d: float,
          **extra) -> dict:
    return {"suite": VERSION, "family": family, "kind": kind, "seed": seed,
            "cell_size": cell_size, "corridor_d": round(float(corridor_d), 4), "holdout": False,
            **extra}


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


def _board_meta(m: Maze, family: str, kind: str, seed, **extra) -> dict:
    g = m.geometry
    _, _, w = widths_along(g, g.course)
    return _meta(family, kind, seed, None, float(w.min()) / BALL_DIAMETER,
                 holes=len(g.holes), course_m=round(course_length(g.course), 4), **extra)


def _builtin(family: str, name: str) -> Maze:
    m = Maze.named(name)
    # the board's own meta (its plan margins) stays; the suite's entries are added
    return dataclasses.replace(m, name=f"{family}/{name}",
                               meta={**m.meta, **_board_meta(m, family, "builtin", None)})


def _metric_specs(family: str, builtins: Sequence[str], seeds: Sequence[int],
                  sizes: Sequence[tuple[float, float]], make: Callable[..., Maze],
                  holdout: Sequence[int] = (), extra: Callable[[Maze], dict] | None = None
                  ) -> list[_Spec]:
    """A family of metric boards: the built-in ones, then ``make(seed=, size=, name=)`` per
    seed (``extra(maze)``: more entries of its meta; ``holdout``: the seeds held out)."""
    out = [_Spec(family, b, functools.partial(_builtin, family, b)) for b in builtins]
    for seed, (w, h) in zip(seeds, sizes, strict=True):
        name = f"gen-s{seed}-{round(w * 1000)}x{round(h * 1000)}mm"

        def build(seed=seed, size=(w, h), name=name) -> Maze:
            m = make(seed=seed, size=size, name=f"{family}/{name}")
            more = extra(m) if extra is not None else {}
            return dataclasses.replace(m, meta={**m.meta, **_board_meta(
                m, family, "generated", seed, holdout=seed in holdout, **more)})

        out.append(_Spec(family, name, build, seed in holdout))
    return out


def _boards_specs() -> list[_Spec]:
    return _metric_specs("boards", BOARD_BUILTINS, BOARD_SEEDS, BOARD_SIZES, board)


def _hard_specs() -> list[_Spec]:
    return _metric_specs("hard", HARD_BUILTINS, HARD_SEEDS, HARD_SIZES, hard_board,
                         HARD_HOLDOUT, lambda m: {"holes_near_turns": len(holes_near_turns(
                             m.geometry, m.course))})


@functools.lru_cache(maxsize=1)
def _specs() -> dict[str, _Spec]:
    specs = _boards_specs() + _hard_specs() + _cells_specs() + _mazes_specs() + _rooms_specs()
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


def names(family: str | None = None, quick: bool = False, holdout: bool | None = None
          ) -> list[str]:
    """Full names (``family/name``) of a family's layouts (all families for None), in a fixed
    order; ``quick``: only the small subset for tests (2-3 per family); ``holdout``: True for
    the held-out layouts only, False for the others, None for both."""
    if family is not None and family not in FAMILIES:
        raise ValueError(f"unknown suite family {family!r}; families: {', '.join(families())}")
    out = []
    for full, spec in _specs().items():
        if family is not None and spec.family != family:
            continue
        if quick and spec.name not in QUICK[spec.family]:
            continue
        if holdout is not None and spec.holdout != bool(holdout):
            continue
        out.append(full)
    return out


def layouts(family: str | None = None, quick: bool = False, holdout: bool | None = None
            ) -> list[Maze]:
    """The layouts of a family (every family for None), built on first use and cached.

    Args:
        family: one of :func:`families`, or None for all.
        quick: only a small subset (2-3 layouts per family) that builds in well under 2 s.
        holdout: True: only the layouts held out of all tuning (``meta["holdout"]``, the hard
            boards of seeds :data:`HARD_HOLDOUT`), for final figures; False: only the others,
            to tune on; None: both.

    Returns:
        ``list[Maze]`` in a fixed order; each maze's ``name`` is ``family/name``.
    """
    return [layout(n) for n in names(family, quick, holdout)]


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


# ---------------------------------------------------------------------------- pictures
PICTURES = BOARD_BUILTINS + HARD_BUILTINS


def metric_boards() -> list[str]:
    """Names of every metric board with a course: the built-in ones (``wooden``, ...) and the
    suite's generated ones (``family/name``)."""
    builtins = [n for n in Maze.names() if n in PICTURES]
    generated = [n for f in ("boards", "hard") for n in names(f)
                 if n.split("/", 1)[1] not in PICTURES]
    return builtins + generated


def _board(name: str) -> Maze:
    return layout(name) if "/" in name else Maze.named(name)


def _mark_board(ax, m: Maze, ring: np.ndarray, labels: bool = True) -> None:
    """Gold diamonds on the passages, red rings round the holes just beyond a turn."""
    from maze.render import draw_points, draw_polyline

    g = m.geometry
    narrow = [p.xy for lo, hi in (TIGHT, NARROW) for p in passages(g, g.course, lo, hi)]
    if narrow:
        draw_points(ax, narrow, color="gold", marker="D", size=40, zorder=7,
                    label="passage (0.2-1 mm a side)" if labels else None)
    for k, t in enumerate(holes_near_turns(g, g.course)):
        x, y, r = g.holes[t.hole]
        draw_polyline(ax, np.c_[x + (r + 0.0012) * np.cos(ring), y + (r + 0.0012)
                                * np.sin(ring)], color="red", lw=1.0, zorder=6,
                      label="hole just beyond a turn" if k == 0 and labels else None)


def write_family_picture(out_dir: str | Path, family: str = "hard") -> Path:
    """``<out_dir>/<family>.png``: every board of a metric family in one picture, four to a
    row, each with its course, passages and holes beyond turns (as :func:`write_pictures`),
    the held-out ones named so; returns the file written."""
    from maze.render import draw_layout, new_figure, save_figure

    mazes = layouts(family)
    fig, axes = new_figure(len(mazes), size=3.0, ncols=4)
    ring = np.linspace(0.0, 2.0 * np.pi, 40)
    for k, (ax, m) in enumerate(zip(axes, mazes, strict=True)):
        f = board_figures(m)
        title = (f"{m.name}{' (held out)' if m.meta.get('holdout') else ''}\n{f['holes']} "
                 f"holes, {f['holes_near_turns']} beyond turns, {f['course_m']:.2f} m")
        draw_layout(ax, m, title=title)
        ax.title.set_fontsize(8)
        _mark_board(ax, m, ring, labels=k == 0)
    handles, names_ = axes[0].get_legend_handles_labels()
    names_ = ["course" if n.startswith("course (") else n for n in names_]
    fig.legend(handles, names_, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, -0.02))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, out / f"{family}.png", dpi=80)


def write_pictures(out_dir: str | Path, boards: Sequence[str] = PICTURES) -> list[Path]:
    """Draw metric boards with their course as ``<out_dir>/<name>.png`` (``/`` in a suite name
    becomes ``_``): the tight passages (0.2-0.4 mm a side) and the narrow ones (0.5-1 mm) as
    gold diamonds, the holes just beyond a turn (:func:`holes_near_turns`) ringed in red, a
    scale bar in centimetres; returns the files written.

    Args:
        out_dir: the folder (created); nothing is written anywhere else.
        boards: built-in board names or suite names (``hard/gen-s1-276x231mm``); see
            :func:`metric_boards` for all of them.
    """
    from maze.render import draw_layout, legend_outside, new_figure, save_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    ring = np.linspace(0.0, 2.0 * np.pi, 40)
    for name in boards:
        m = _board(name)
        f = board_figures(m)
        title = (f"{name}: {f['holes']} holes ({f['holes_near_turns']} beyond turns), "
                 f"{f['waypoints']} waypoints, {f['course_m']:.2f} m")
        fig, (ax,) = new_figure(1, size=5)
        draw_layout(ax, m, title=title)
        _mark_board(ax, m, ring)
        legend_outside(ax, ncol=3)
        written.append(save_figure(fig, out / f"{name.replace('/', '_')}.png"))
    return written


MEASURE_HEAD = ("board", "size mm", "corridor D", "holes", "at turns", "gap mm",
                "passages (mm a side)", "course m", "waypoints", "margins mm", "holdout")


def measure_rows(boards: Sequence[str] | None = None) -> list[tuple[str, ...]]:
    """One row of :data:`MEASURE_HEAD` per metric board (default :func:`metric_boards`): the
    corridors' width across the course (ball diameters, passages left out), holes, holes just
    beyond a turn and their edge's distance from the corner, the passages of 0.2-0.4 mm a side
    with their room, the course's length and waypoints, the plan margins (walls / holes), and
    whether the board is held out."""
    rows = []
    for name in boards if boards is not None else metric_boards():
        m = _board(name)
        f = board_figures(m)
        c, gap = f["corridor_d"], f["turn_gap_mm"]
        rows.append((
            name, f"{f['size_mm'][0]:g} x {f['size_mm'][1]:g}",
            f"{c[0]:.2f}-{c[1]:.2f}" if c else "-", str(f["holes"]),
            str(f["holes_near_turns"]), f"{gap[0]:.1f}-{gap[1]:.1f}" if gap else "-",
            f"{f['tight_passages']}: " + ", ".join(f"{v:.2f}" for v in f["tight_room_mm"])
            if f["tight_passages"] else "0", f"{f['course_m']:.3f}", str(f["waypoints"]),
            f"{f['margin_mm']:.2f} / {f['hole_margin_mm']:.2f}",
            "yes" if m.meta.get("holdout") else "",
        ))
    return rows


def measure_table(boards: Sequence[str] | None = None) -> str:
    """:func:`measure_rows` as a Markdown table."""
    rows = measure_rows(boards)
    head = "| " + " | ".join(MEASURE_HEAD) + " |"
    rule = "|" + "|".join("---" for _ in MEASURE_HEAD) + "|"
    return "\n".join([head, rule] + ["| " + " | ".join(r) + " |" for r in rows])


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m maze.suite [--list] [--measure] [--pictures DIR] [--figures NAME]``."""
    parser = argparse.ArgumentParser(prog="python -m maze.suite", description=__doc__.split(
        "\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list families and layouts")
    parser.add_argument("--measure", action="store_true",
                        help="print the metric boards' figures as a Markdown table")
    parser.add_argument("--pictures", metavar="DIR",
                        help="draw every metric board into DIR (written nowhere else)")
    parser.add_argument("--figures", metavar="NAME", action="append", default=[],
                        help="print a board's figures (a built-in name or family/name)")
    args = parser.parse_args(argv)
    if not (args.list or args.pictures or args.figures or args.measure):
        args.list = True
    if args.list:
        for family, text in describe().items():
            mazes = layouts(family)
            sides = [max(m.size_m) for m in mazes]
            print(f"{family}: {len(mazes)} layouts, {min(sides):.3f}-{max(sides):.3f} m a side"
                  f" -- {text}")
            for m in mazes:
                print(f"  {m.name:<34} {m.size_m[0]:.3f} x {m.size_m[1]:.3f} m  "
                      f"corridor {m.meta['corridor_d']:.2f} d"
                      + ("  (held out)" if m.meta.get("holdout") else ""))
    if args.measure:
        print(measure_table())
    for name in args.figures:
        try:
            print(name, board_figures(_board(name)))
        except LayoutError as exc:
            parser.error(str(exc))
    if args.pictures:
        for path in [*write_pictures(args.pictures, metric_boards()),
                     write_family_picture(args.pictures, "hard")]:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
