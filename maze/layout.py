"""Maze layouts: walls, holes, start and goal on a grid of square cells.

A layout is the overhead map of the board (reference, section 3.1: "the structure of the maze is
given as a one-hot encoded array"). It knows nothing of physics; the board (`maze.board`) builds
bodies from it and the planners read its free space.

Conventions (ARCHITECTURE.md): arrays are indexed ``[row, col]`` with row 0 at the top of the
picture; the world frame has its origin at the board centre, ``+x`` to the right (increasing
column) and ``+y`` up (decreasing row), in metres.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from maze.geometry import (
    DEFAULT_HOLE_CLEARANCE,
    DEFAULT_MARGIN,
    STEEL_BALL_RADIUS,
    Geometry,
    LayoutError,
    Raster,
    _as_point,
    _fmt,
    default_clearance,
)

logger = logging.getLogger(__name__)

WALL, FREE, START, GOAL, HOLE = "#", ".", "S", "G", "O"
_CHARS = {WALL, FREE, START, GOAL, HOLE}
DEFAULT_CELL_SIZE = 0.02  # metres; a 12x12 layout is then 24 cm wide, like a hand-held labyrinth
BOARD_GRID_CELL = 0.001  # metres: cell of the grid view of a metric board (pictures, maps)
BOARD_SUFFIXES = (".yaml", ".yml")

__all__ = ["DEFAULT_CELL_SIZE", "CourseMargins", "LayoutError", "Maze", "course_margins",
           "load_maze"]


Cell = tuple[int, int]


def _as_cell(value, what: str) -> Cell | None:
    if value is None:
        return None
    arr = np.asarray(value).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
        raise LayoutError(f"{what} must be a (row, col) pair of integers, got {value!r}")
    return int(arr[0]), int(arr[1])


def _grid_array(value, what: str) -> np.ndarray:
    """A 2-D bool grid from an array-like of 0/1 or booleans, with a clear error otherwise."""
    try:
        arr = np.asarray(value)
    except ValueError:
        lengths = [len(row) if hasattr(row, "__len__") else 1 for row in value]
        raise LayoutError(f"{what} must be a rectangular 2-D array: its rows have different "
                          f"lengths {lengths}") from None
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise LayoutError(f"{what} must be a 2-D array, got shape {arr.shape}")
    if arr.dtype == bool:
        return arr.copy()
    if arr.dtype.kind in "iuf":
        bad = np.argwhere(~np.isin(arr, (0, 1)))
    else:  # object, strings, ...: judge each value
        def ok(v) -> bool:
            return isinstance(v, bool | np.bool_) or (
                isinstance(v, int | float | np.integer | np.floating) and v in (0, 1))

        bad = np.argwhere(~np.vectorize(ok, otypes=[bool])(arr))
    if len(bad):
        r, c = (int(v) for v in bad[0])
        v = arr[r, c]
        v = v.item() if isinstance(v, np.generic) else v
        raise LayoutError(f"{what} must be boolean or 0/1, found value {v!r} at row {r}, col {c}")
    return arr.astype(bool)


@dataclass(frozen=True, eq=False)
class Maze:
    """A board: a grid layout, or a metric board with a grid view of it.

    A grid layout is the overhead map of a block maze: walls, holes, a start and a goal on square
    cells (any size; reference, section 3.1: "the structure of the maze is given as a one-hot
    encoded array"). A metric board (:meth:`from_geometry`, a YAML board file) is given directly
    in metres; its grid view (:attr:`walls`, :attr:`holes` at :attr:`cell_size`, 1 mm by
    default) serves pictures and maps. Both expose the same world model, :attr:`geometry`, which
    physics, env, planners and controllers read.

    Attributes:
        walls: ``(H, W)`` bool, True where a wall block stands (the grid view of a board: cells
            whose centre lies in a wall).
        holes: ``(H, W)`` bool, True where the board has a hole (centre over a hole).
        start: ``(row, col)`` of the start cell, or None (the env then draws one).
        goal: ``(row, col)`` of the goal cell, or None (the env then draws one).
        cell_size: edge of a square cell, metres.
        name: a label for pictures and logs.
        meta: the header of a text layout (``key: value`` pairs) and any other notes.
    """

    walls: np.ndarray
    holes: np.ndarray | None = None
    start: Cell | None = None
    goal: Cell | None = None
    cell_size: float = DEFAULT_CELL_SIZE
    name: str = "maze"
    meta: dict = field(default_factory=dict)
    # A metric board's own description (set by from_geometry; None for grid layouts).
    board: Geometry | None = field(default=None, kw_only=True, repr=False)
    board_start: np.ndarray | None = field(default=None, kw_only=True, repr=False)
    board_goal: np.ndarray | None = field(default=None, kw_only=True, repr=False)

    def __post_init__(self) -> None:
        walls = _grid_array(self.walls, "walls")
        holes = (np.zeros_like(walls) if self.holes is None
                 else _grid_array(self.holes, "holes"))
        if holes.shape != walls.shape:
            raise LayoutError(f"holes shape {holes.shape} differs from walls shape {walls.shape}")
        holes = holes & ~walls
        try:
            cell_size = float(self.cell_size)
        except (TypeError, ValueError):
            raise LayoutError(f"cell_size must be a number of metres, got {self.cell_size!r}"
                              ) from None
        if not math.isfinite(cell_size) or cell_size <= 0:
            raise LayoutError(f"cell_size must be a positive number of metres, got "
                              f"{self.cell_size!r}")
        free = ~walls & ~holes
        if not free.any():
            raise LayoutError(f"layout {self.name!r} has no free cell")
        walls.setflags(write=False)
        holes.setflags(write=False)
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "holes", holes)
        object.__setattr__(self, "cell_size", cell_size)
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "meta", dict(self.meta or {}))
        for what in ("start", "goal"):
            cell = _as_cell(getattr(self, what), what)
            if cell is not None:
                r, c = cell
                if not (0 <= r < walls.shape[0] and 0 <= c < walls.shape[1]):
                    raise LayoutError(f"{what} {cell} is outside the {walls.shape} grid")
                if walls[r, c]:
                    raise LayoutError(f"{what} {cell} is on a wall")
                if holes[r, c]:
                    raise LayoutError(f"{what} {cell} is on a hole")
            object.__setattr__(self, what, cell)

    # ------------------------------------------------------------------ the world model
    @property
    def is_board(self) -> bool:
        """True for a metric board (:meth:`from_geometry`), False for a grid layout."""
        return self.board is not None

    @property
    def geometry(self) -> Geometry:
        """The board in metres (walls, holes, pits, course): the one world model.

        A grid layout's walls are its merged wall cells as rectangles and its holes its hole
        cells as square holes (``pits``); a metric board's are its own.
        """
        if self.board is not None:
            return self.board
        cache = self.__dict__.setdefault("_cache", {})
        if "geometry" not in cache:
            cache["geometry"] = Geometry.from_grid(self.walls, self.holes, self.cell_size,
                                                   source=self.name)
        return cache["geometry"]

    @property
    def start_xy(self) -> np.ndarray | None:
        """``(2,)`` start point in world metres (a grid's start cell centre), or None."""
        if self.board is not None:
            return None if self.board_start is None else self.board_start.copy()
        return None if self.start is None else self.cell_to_world(self.start)

    @property
    def goal_xy(self) -> np.ndarray | None:
        """``(2,)`` goal point in world metres (a grid's goal cell centre), or None."""
        if self.board is not None:
            return None if self.board_goal is None else self.board_goal.copy()
        return None if self.goal is None else self.cell_to_world(self.goal)

    @property
    def margin(self) -> float:
        """What a plan keeps beyond the ball's radius from walls on this layout, metres: the
        board file's ``margin``, else 1 mm (:func:`maze.geometry.default_clearance`)."""
        return float(self.meta.get("margin", DEFAULT_MARGIN))

    @property
    def hole_margin(self) -> float:
        """What a plan keeps outside the holes' edges on this layout, metres: the board file's
        ``hole_margin``, else 1 mm."""
        return float(self.meta.get("hole_margin", DEFAULT_HOLE_CLEARANCE))

    def clearances(self, ball_radius: float = STEEL_BALL_RADIUS) -> tuple[float, float]:
        """``(clearance, hole_clearance)`` a plan keeps on this layout for a ball of
        ``ball_radius`` metres: the radius plus :attr:`margin` from walls and the frame, and
        :attr:`hole_margin` outside every hole's edge. The one rule every part (planners, the
        follower, runs, reports, pictures) uses.

        Raises:
            ValueError: ``ball_radius`` is not a positive finite number.
        """
        from maze.numbers import plain

        if isinstance(ball_radius, bool) or not isinstance(ball_radius, int | float | np.number) \
                or not math.isfinite(ball_radius) or ball_radius <= 0:
            raise ValueError(f"ball_radius must be a positive number of metres, got "
                             f"{plain(ball_radius)}")
        return default_clearance(float(ball_radius), self.margin), self.hole_margin

    @property
    def course(self) -> np.ndarray | None:
        """``(M, 2)`` the layout's own course (ordered waypoints, metres), or None."""
        return self.geometry.course

    # ------------------------------------------------------------------ grid view
    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(H, W)`` in cells."""
        return self.walls.shape  # type: ignore[return-value]

    @property
    def size_m(self) -> tuple[float, float]:
        """Playing area ``(width, height)`` in metres."""
        if self.board is not None:
            return self.board.size
        h, w = self.shape
        return w * self.cell_size, h * self.cell_size

    @property
    def free(self) -> np.ndarray:
        """``(H, W)`` bool: cells the ball may roll on (neither wall nor hole)."""
        return ~self.walls & ~self.holes

    def free_cells(self) -> np.ndarray:
        """``(N, 2)`` int ``(row, col)`` of every free cell, row-major order."""
        return np.argwhere(self.free)

    def cell_to_world(self, rc) -> np.ndarray:
        """Centre of cell(s) ``(row, col)`` in world metres: ``(2,)`` or ``(N, 2)`` float."""
        rc = np.asarray(rc, dtype=float)
        h, w = self.shape
        x = (rc[..., 1] + 0.5 - w / 2.0) * self.cell_size
        y = (h / 2.0 - rc[..., 0] - 0.5) * self.cell_size
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy) -> np.ndarray:
        """Cell(s) ``(row, col)`` containing world point(s) ``(x, y)``: ``(2,)`` or ``(N, 2)`` int.

        Points outside the board map to indices outside ``[0, H) x [0, W)``; use
        :meth:`contains` to check.
        """
        xy = np.asarray(xy, dtype=float)
        h, w = self.shape
        col = np.floor(xy[..., 0] / self.cell_size + w / 2.0)
        row = np.floor(h / 2.0 - xy[..., 1] / self.cell_size)
        return np.stack([row, col], axis=-1).astype(int)

    def contains(self, xy) -> np.ndarray | bool:
        """Whether world point(s) lie in the playing area."""
        inside = self.geometry.contains(xy)
        return bool(inside) if np.ndim(inside) == 0 else inside

    def is_free_point(self, xy) -> bool:
        """True when a world point lies in the playing area, off every wall and hole."""
        g = self.geometry
        p = np.asarray(xy, dtype=float).reshape(2)
        return bool(g.contains(p) and g.wall_distance(p) > 0 and g.hole_at(p) < 0)

    # ------------------------------------------------------------------ exact queries
    def clearance_at(self, xy, px_per_cell: int | None = None) -> np.ndarray:
        """Exact distance (metres) from world point(s) to the nearest wall, hole or the frame;
        0 inside an obstacle or off the board. (``px_per_cell`` is accepted for older callers
        and ignored: the answer no longer depends on a raster.)"""
        del px_per_cell
        g = self.geometry
        xy = np.asarray(xy, dtype=float)
        d = np.minimum(g.wall_distance(xy), g.hole_distance(xy))
        return np.where(g.hole_at(xy) >= 0, 0.0, d)

    def segment_clear(self, a, b, clearance: float, hole_clearance: float | None = None,
                      px_per_cell: int | None = None):
        """Whether a ball centre can travel straight from ``a`` to ``b`` keeping ``clearance``
        from walls and the frame and ``hole_clearance`` (default: ``clearance``) from holes.

        Exact (:meth:`maze.geometry.Geometry.segment_clear`); vectorised over ``(N, 2)`` ends.
        """
        del px_per_cell
        hc = clearance if hole_clearance is None else hole_clearance
        return self.geometry.segment_clear(a, b, clearance, hc)

    def fits(self, xy, clearance: float, hole_clearance: float = 0.0):
        """Whether a ball centre at world point(s) keeps the clearances (exact)."""
        ok = self.geometry.fits(xy, clearance, hole_clearance)
        return bool(ok) if np.ndim(ok) == 0 else ok

    # ------------------------------------------------------------------ images
    def raster(self, px_per_cell: int = 8) -> np.ndarray:
        """Overhead image of the grid view, ``(H * p, W * p)`` uint8.

        255 is free floor, 128 a hole, 0 a wall.
        """
        p = int(px_per_cell)
        if p < 1:
            raise LayoutError(f"px_per_cell must be a positive integer, got {px_per_cell}")
        img = np.full(self.shape, 255, dtype=np.uint8)
        img[self.holes] = 128
        img[self.walls] = 0
        return np.kron(img, np.ones((p, p), dtype=np.uint8))

    def distance_map(self, px_per_cell: int = 10) -> np.ndarray:
        """Exact distance from each raster pixel centre to the nearest wall, hole or the frame.

        Returns:
            ``(H * p, W * p)`` float32 metres; 0 inside walls and holes. A point whose value is
            at least the ball radius can hold the ball's centre without touching a wall.
        """
        key = ("distance_map", int(px_per_cell))
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            h, w = self.shape
            res = self.cell_size / int(px_per_cell)
            raster = Raster(res, (h * int(px_per_cell), w * int(px_per_cell)),
                            -w * self.cell_size / 2, h * self.cell_size / 2)
            dist = self.clearance_at(raster.centres()).astype(np.float32)
            dist.setflags(write=False)
            cache[key] = dist
        return cache[key]

    def to_ascii(self) -> str:
        """The layout as text in the format :meth:`from_ascii` reads (header included).

        Raises:
            LayoutError: for a metric board (write it with :meth:`to_yaml`).
        """
        if self.is_board:
            raise LayoutError(f"{self.name!r} is a metric board: it has no text form; use "
                              f"to_yaml()")
        grid = np.full(self.shape, FREE, dtype="<U1")
        grid[self.walls] = WALL
        grid[self.holes] = HOLE
        if self.start is not None:
            grid[self.start] = START
        if self.goal is not None:
            grid[self.goal] = GOAL
        header = [f"cell_size: {self.cell_size:g}"]
        header += [f"{k}: {v}" for k, v in self.meta.items() if k != "cell_size"]
        return "\n".join(header + ["".join(row) for row in grid]) + "\n"

    def to_yaml(self) -> str:
        """The board (grid or metric) as a YAML board file in metres (see :meth:`from_yaml`)."""
        import yaml

        g = self.geometry
        d: dict = {"name": self.name, "size": [float(v) for v in g.size],
                   "walls": g.walls.tolist()}
        if len(g.holes):
            d["holes"] = g.holes.tolist()
        if len(g.pits):
            d["pits"] = g.pits.tolist()
        for key, p in (("start", self.start_xy), ("goal", self.goal_xy)):
            if p is not None:
                d[key] = [float(v) for v in p]
        if g.course is not None:
            d["course"] = g.course.tolist()
        for key in ("margin", "hole_margin"):
            if key in self.meta:
                d[key] = float(self.meta[key])
        return yaml.safe_dump(d, sort_keys=False, default_flow_style=None)

    def with_start_goal(self, start: Cell | None, goal: Cell | None) -> Maze:
        """A copy with another start and goal cell (grid layouts)."""
        if self.is_board:
            return self.with_points(None if start is None else self.cell_to_world(start),
                                    None if goal is None else self.cell_to_world(goal))
        return Maze(self.walls, self.holes, start, goal, self.cell_size, self.name, dict(self.meta))

    def with_points(self, start_xy=None, goal_xy=None) -> Maze:
        """A copy with another start and goal point (world metres; None: none)."""
        if not self.is_board:
            cells = [None if p is None else tuple(int(v) for v in self.world_to_cell(p))
                     for p in (start_xy, goal_xy)]
            return self.with_start_goal(*cells)
        g = self.board
        return Maze.from_geometry(g.size, g.walls, g.holes, start_xy, goal_xy, g.course,
                                  self.name, pits=g.pits, grid_cell=self.cell_size,
                                  source=g.source, margin=self.meta.get("margin"),
                                  hole_margin=self.meta.get("hole_margin"))

    def __repr__(self) -> str:
        if self.is_board:
            g = self.board
            return (f"Maze({self.name!r}, board {g.size[0] * 1000:g} x {g.size[1] * 1000:g} mm, "
                    f"{len(g.walls)} walls, {len(g.holes) + len(g.pits)} holes, "
                    f"course={'none' if g.course is None else len(g.course)})")
        h, w = self.shape
        return (
            f"Maze({self.name!r}, {h}x{w} cells of {self.cell_size * 1000:g} mm, "
            f"start={self.start}, goal={self.goal}, holes={int(self.holes.sum())})"
        )

    # ------------------------------------------------------------------ metric boards
    @classmethod
    def from_geometry(
        cls,
        size,
        walls=(),
        holes=(),
        start=None,
        goal=None,
        course=None,
        name: str | None = None,
        *,
        pits=None,
        ball_radius: float = STEEL_BALL_RADIUS,
        grid_cell: float = BOARD_GRID_CELL,
        source: str = "<geometry>",
        lines: dict | None = None,
        margin: float | None = None,
        hole_margin: float | None = None,
    ) -> Maze:
        """A metric board: everything in metres, world frame, origin at the area's centre.

        Args:
            size: ``(width, height)`` of the playing area; its edge is the board's frame.
            walls: ``(K, 4)`` axis-aligned wall rectangles ``(x_min, y_min, x_max, y_max)``.
            holes: ``(N, 3)`` round holes ``(x, y, radius)``.
            start: ``(x, y)`` start point, or None.
            goal: ``(x, y)`` goal point, or None.
            course: ``(M, 2)`` the ordered route a person would draw, or None.
            name: a label.
            pits: ``(P, 4)`` square holes (rectangles), as a grid's hole cells.
            ball_radius: the ball a start and goal must fit (default the classic steel ball).
            grid_cell: cell of the grid view (:attr:`walls`, :attr:`holes`), metres.
            source: the file it came from, for messages.
            lines: line numbers of the file's items, for messages (see :class:`Geometry`).
            margin: what a plan keeps beyond the ball's radius from walls on this board, m
                (None: 1 mm); give less where the route's passages leave less.
            hole_margin: what a plan keeps outside the holes' edges, m (None: 1 mm).

        Raises:
            LayoutError: naming the source, the field and the index of the offending item.
        """
        g = Geometry(size, walls, holes, pits, course, source=source, lines=lines)
        points = {}
        for what, value, end in (("start", start, 0), ("goal", goal, -1)):
            p = _as_point(value, what, g._loc)
            by_course = p is None and g.course is not None
            if by_course:  # a board with a course runs from its first waypoint to its last
                p = g.course[end].copy()
            if p is not None:
                problem = _fit_problem(g, p, float(ball_radius))
                if problem:
                    whose = (f" (the course's {'first' if end == 0 else 'last'} waypoint, "
                             f"{g._loc('course', end if end == 0 else len(g.course) - 1)})"
                             if by_course else "")
                    raise LayoutError(f"{g._loc(what)}{whose} ({_fmt(p[0])}, {_fmt(p[1])}) m "
                                      f"{problem}")
            points[what] = p
        try:
            grid_cell = float(grid_cell)
        except (TypeError, ValueError):
            raise LayoutError(f"grid_cell must be a number of metres, got {grid_cell!r}"
                              ) from None
        if not (math.isfinite(grid_cell) and grid_cell > 0):
            raise LayoutError(f"grid_cell must be a positive number of metres, got {grid_cell}")
        raster = Raster.over(g.size, grid_cell)
        wall_grid, hole_grid = g.masks(raster)
        cells = {}
        for what, p in points.items():
            if p is not None:
                rc = np.clip(raster.pixel_of(p), 0, np.array(raster.shape) - 1)
                cells[what] = (int(rc[0]), int(rc[1])) if not (
                    wall_grid[rc[0], rc[1]] or hole_grid[rc[0], rc[1]]) else None
            else:
                cells[what] = None
        label = name if name is not None else (
            Path(source).stem if source not in ("<geometry>", "") else "board")
        meta = {}
        for what, value in (("margin", margin), ("hole_margin", hole_margin)):
            if value is not None:
                v = float(np.asarray(value, dtype=float).reshape(-1)[0]) if np.size(value) == 1 \
                    else math.nan
                if not (math.isfinite(v) and v >= 0):
                    raise LayoutError(f"{g._loc(what)} must be a number of metres >= 0, got "
                                      f"{value!r}")
                meta[what] = v
        if g.course is not None and (margin is None or hole_margin is None):
            rule = course_margins(g, float(ball_radius))
            for what, given, value in (("margin", margin, rule.margin),
                                       ("hole_margin", hole_margin, rule.hole_margin)):
                if given is None and value < (DEFAULT_MARGIN if what == "margin"
                                              else DEFAULT_HOLE_CLEARANCE) - 1e-12:
                    meta[what] = value
            lowered = [k for k in ("margin", "hole_margin") if k in meta and (
                k == "margin" and margin is None or k == "hole_margin" and hole_margin is None)]
            if lowered:
                logger.info("%s: no %s given: the plan keeps %s, the most (up to 1 mm) that "
                            "leaves the course open; %s", label, " or ".join(lowered),
                            " and ".join(f"{meta[k] * 1000:.2f} mm from "
                                         f"{'walls beyond the ball' if k == 'margin' else 'holes'}"
                                         for k in lowered), rule.note)
            for text in rule.blocked:
                logger.warning("%s: %s", label, text)
        return cls(wall_grid, hole_grid, cells["start"], cells["goal"], grid_cell, label, meta,
                   board=g, board_start=points["start"], board_goal=points["goal"])

    @classmethod
    def from_yaml(cls, text: str, source: str = "<yaml>", name: str | None = None) -> Maze:
        """Parse a YAML board file.

        Format (metres unless ``units: mm``)::

            name: my-board            # optional
            units: mm                 # optional: m (default) or mm
            size: [276, 231]          # playing area, width x height
            walls:                    # axis-aligned rectangles
              - [x_min, y_min, x_max, y_max]
            holes:                    # round holes
              - [x, y, radius]
            start: [x, y]             # optional
            goal: [x, y]              # optional
            course:                   # optional: the route a person would draw
              - [x, y]
            margin: 0.1               # optional: what a plan keeps beyond the ball's radius
                                      # from walls (default 1 mm; less where passages are tight)
            hole_margin: 0.5          # optional: what it keeps outside holes (default 1 mm)

        Raises:
            LayoutError: naming the file, the line, the field and the index of the problem.
        """
        import yaml

        try:
            data = yaml.safe_load(text)
            root = yaml.compose(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f", line {mark.line + 1}" if mark is not None else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise LayoutError(f"{source}{where}: not valid YAML ({problem})") from None
        if not isinstance(data, dict):
            raise LayoutError(f"{source}: a board file is a mapping of fields (size, walls, "
                              f"holes, start, goal, course), got {type(data).__name__}")
        known = ("name", "units", "size", "walls", "holes", "pits", "start", "goal", "course",
                 "margin", "hole_margin")
        unknown = [k for k in data if k not in known]
        lines = _yaml_lines(root)
        if unknown:
            k = unknown[0]
            raise LayoutError(f"{source}, line {lines.get(str(k), '?')}: unknown field {k!r}; "
                              f"a board has {', '.join(known)}")
        if data.get("size") is None:
            raise LayoutError(f"{source}: the field 'size' (playing area, [width, height]) is "
                              f"missing")
        units = data.get("units", "m")
        if units not in ("m", "mm"):
            raise LayoutError(f"{source}, line {lines.get('units', '?')}: units must be 'm' or "
                              f"'mm', got {units!r}")
        scale = 0.001 if units == "mm" else 1.0
        fields = {}
        for key in ("size", "walls", "holes", "pits", "start", "goal", "course", "margin",
                    "hole_margin"):
            if key in data and data[key] is not None:
                fields[key] = _numbers(data[key], key, source, lines) * scale
        label = data.get("name", name)
        if label is not None and not isinstance(label, str | int | float):
            raise LayoutError(f"{source}, line {lines.get('name', '?')}: name must be text, got "
                              f"{label!r}")
        return cls.from_geometry(
            fields["size"], fields.get("walls"), fields.get("holes"), fields.get("start"),
            fields.get("goal"), fields.get("course"),
            str(label) if label is not None else None, pits=fields.get("pits"), source=source,
            lines=lines, margin=fields.get("margin"), hole_margin=fields.get("hole_margin"))

    # ------------------------------------------------------------------ loaders
    @classmethod
    def from_array(
        cls,
        walls,
        holes=None,
        start: Cell | None = None,
        goal: Cell | None = None,
        cell_size: float = DEFAULT_CELL_SIZE,
        name: str = "array",
    ) -> Maze:
        """A maze from a bool / 0-1 wall array (and optionally a hole array)."""
        return cls(walls, holes, start, goal, cell_size, name)

    @classmethod
    def from_ascii(cls, text: str, name: str = "ascii", source: str = "<text>") -> Maze:
        """Parse a text layout.

        Format: optional leading ``key: value`` header lines (``cell_size`` in metres, ``name``,
        free-form others kept in :attr:`meta`), then one line per row of ``#`` wall, ``.`` free,
        ``S`` start, ``G`` goal, ``O`` hole. Blank lines and lines starting with ``;`` are ignored.

        Raises:
            LayoutError: naming the source, line and column of the problem.
        """
        meta: dict = {}
        rows: list[tuple[int, str]] = []
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.rstrip()
            if not line.strip() or line.lstrip().startswith(";"):
                continue
            if not rows and ":" in line:
                key, _, value = line.partition(":")
                meta[key.strip()] = value.strip()
                continue
            rows.append((lineno, line))
        if not rows:
            raise LayoutError(f"{source}: no grid rows found")
        width = len(rows[0][1])
        for lineno, line in rows:
            if len(line) != width:
                raise LayoutError(
                    f"{source}, line {lineno}: row has {len(line)} characters, "
                    f"expected {width} like line {rows[0][0]}"
                )
            for col, ch in enumerate(line, start=1):
                if ch not in _CHARS:
                    raise LayoutError(
                        f"{source}, line {lineno}, column {col}: unknown character {ch!r} "
                        f"(expected one of '#', '.', 'S', 'G', 'O')"
                    )
        grid = np.array([list(line) for _, line in rows])
        cell_size = DEFAULT_CELL_SIZE
        if "cell_size" in meta:
            try:
                cell_size = float(meta.pop("cell_size"))
            except ValueError as exc:
                raise LayoutError(f"{source}: cell_size is not a number ({exc})") from None
        name = meta.pop("name", name)
        marks = {}
        for ch, what in ((START, "start"), (GOAL, "goal")):
            found = np.argwhere(grid == ch)
            if len(found) > 1:
                where = ", ".join(
                    f"line {rows[r][0]} column {c + 1}" for r, c in found[:3].tolist()
                )
                raise LayoutError(
                    f"{source}: {len(found)} {what}s ({ch!r}) at {where}; one allowed"
                )
            marks[what] = tuple(int(v) for v in found[0]) if len(found) else None
        try:
            return cls(
                grid == WALL, grid == HOLE, marks["start"], marks["goal"], cell_size, name, meta
            )
        except LayoutError as exc:
            raise LayoutError(f"{source}: {exc}") from None

    @classmethod
    def from_file(cls, path: str | Path, cell_size: float | None = None) -> Maze:
        """Load a layout: ``.txt`` (ascii), ``.npy`` (bool / 0-1 walls), ``.png`` (dark = wall)
        or a metric board file ``.yaml`` / ``.yml`` (see :meth:`from_yaml`).

        Args:
            path: the file.
            cell_size: metres per cell; overrides a text header. Default 0.02 for images/arrays.
        """
        path = Path(path)
        if not path.is_file():
            raise LayoutError(f"{path}: no such layout file")
        suffix = path.suffix.lower()
        if suffix in BOARD_SUFFIXES:
            if cell_size is not None:
                raise LayoutError(f"{path}: a board file is metric; cell_size does not apply")
            try:
                text = path.read_text(encoding="utf-8")
            except UnicodeDecodeError as exc:
                raise LayoutError(f"{path}: not a text file ({exc})") from None
            return cls.from_yaml(text, source=str(path), name=path.stem)
        if suffix == ".txt":
            try:
                text = path.read_text(encoding="utf-8")
            except UnicodeDecodeError as exc:
                raise LayoutError(f"{path}: not a text file ({exc})") from None
            m = cls.from_ascii(text, name=path.stem, source=str(path))
            if cell_size is not None:
                m = cls(m.walls, m.holes, m.start, m.goal, cell_size, m.name, m.meta)
            return m
        size = DEFAULT_CELL_SIZE if cell_size is None else cell_size
        if suffix == ".npy":
            try:
                arr = np.load(path, allow_pickle=False)
            except (ValueError, OSError) as exc:
                raise LayoutError(f"{path}: unreadable .npy file ({exc})") from None
            try:
                return cls(arr, None, None, None, size, path.stem)
            except LayoutError as exc:
                raise LayoutError(f"{path}: {exc}") from None
        if suffix == ".png":
            return cls.from_image(path, cell_size=size)
        raise LayoutError(f"{path}: unknown layout format {suffix!r} (use .txt, .npy, .png or "
                          f".yaml)")

    @classmethod
    def from_image(cls, path: str | Path, cell_size: float = DEFAULT_CELL_SIZE) -> Maze:
        """Load a black-and-white picture, one pixel per cell: dark (< 128) is wall.

        The image must be binary (only near-black and near-white pixels) so that a photograph or
        an anti-aliased drawing is refused rather than guessed at.
        """
        import cv2

        path = Path(path)
        img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if img is None:
            raise LayoutError(f"{path}: unreadable image")
        mid = (img > 32) & (img < 224)
        if mid.any():
            r, c = np.argwhere(mid)[0]
            raise LayoutError(
                f"{path}: image is not binary: pixel (row {r}, col {c}) has grey level "
                f"{int(img[r, c])}; use black (wall) and white (free) only"
            )
        try:
            return cls(img < 128, None, None, None, cell_size, path.stem)
        except LayoutError as exc:
            raise LayoutError(f"{path}: {exc}") from None

    @classmethod
    def names(cls) -> list[str]:
        """Names of the built-in layouts (``maze/layouts/*.txt``) and boards
        (``maze/boards/*.yaml``)."""
        return sorted(_builtin_files())

    @classmethod
    def named(cls, name: str) -> Maze:
        """A built-in layout or board by name; see :meth:`names`."""
        files = _builtin_files()
        if name not in files:
            raise LayoutError(f"unknown layout {name!r}; built-in layouts: "
                              f"{', '.join(sorted(files))}")
        res = files[name]
        text = res.read_text(encoding="utf-8")
        if res.name.endswith(".txt"):
            return cls.from_ascii(text, name=name, source=res.name)
        return cls.from_yaml(text, source=res.name, name=name)




MARGIN_ROOM = 1.5e-4  # m: what the margin rule leaves a side where the course is tightest
MARGIN_STEP = 1e-5  # m: the rule's margins are whole hundredths of a millimetre (rounded down)


@dataclass(frozen=True)
class CourseMargins:
    """The plan margins a board's course leaves open (:func:`course_margins`).

    Attributes:
        margin: beyond the ball's radius from walls, metres (at most 1 mm).
        hole_margin: outside the holes' edges, metres (at most 1 mm).
        note: where the course is tightest (segment, point, room, obstacle), for the log.
        blocked: one message per segment the ball cannot follow at all (naming the obstacle).
    """

    margin: float
    hole_margin: float
    note: str
    blocked: tuple[str, ...] = ()


def course_margins(g: Geometry, ball_radius: float = STEEL_BALL_RADIUS) -> CourseMargins:
    """The largest plan margins (each at most 1 mm) that keep a board's course open.

    The rule for a board given without ``margin`` (or ``hole_margin``): measure exactly what
    every course segment keeps from the walls and the frame beyond the ball's radius, and
    from the holes' edges (:func:`maze.measure.course_room`); the margin is the least of these
    less :data:`MARGIN_ROOM` (so that the plan's free band in the tightest passage stays 0.3 mm
    wide: the planners refine their raster for necks of 0.2 mm and more,
    ``planners.cspace.MIN_NECK``), rounded down to 0.01 mm, and at most 1 mm
    (:data:`maze.geometry.DEFAULT_MARGIN`). A segment the ball cannot follow at all (through a
    wall, over a hole) does not count; it is named in ``blocked``.

    Args:
        g: the board, with a course.
        ball_radius: the ball the course is for, metres.

    Raises:
        LayoutError: the board has no course.
    """
    import shapely

    from maze.measure import course_room

    if g.course is None:
        raise LayoutError(f"{g.source}: no course to take margins from")
    room = course_room(g, None, ball_radius)
    c = g.course
    blocked = []
    for i in room.blocked():
        if room.wall[i] < ball_radius - 1e-9:
            k = int(room.wall_index[i])
            what = f"walls[{k}]" if k >= 0 else "the frame"
            how = ("runs through" if room.wall[i] <= 0 else
                   f"passes {room.wall[i] * 1000:.2f} mm from")
        else:
            what, how = f"holes[{int(room.hole_index[i])}]", "crosses"
        blocked.append(f"course segment {i} ({i} -> {i + 1}, {_fmt(c[i, 0])}, {_fmt(c[i, 1])} -> "
                       f"{_fmt(c[i + 1, 0])}, {_fmt(c[i + 1, 1])} m) {how} {what}, closer than "
                       f"the ball's radius ({ball_radius * 1000:.2f} mm) allows: the ball cannot "
                       f"follow it")

    def rounded(v: float, cap: float) -> float:
        return max(0.0, min(cap, round(math.floor((v - MARGIN_ROOM) / MARGIN_STEP + 1e-6)
                                       * MARGIN_STEP, 9)))

    i = room.tightest()
    if i is None:
        return CourseMargins(DEFAULT_MARGIN, DEFAULT_HOLE_CLEARANCE,
                             "no course segment is open to the ball", tuple(blocked))
    side = float(room.wall[i]) - ball_radius
    margin = rounded(side, DEFAULT_MARGIN)
    k = int(room.wall_index[i])
    seg = shapely.LineString(c[i:i + 2])
    if k >= 0:
        near = shapely.get_coordinates(shapely.shortest_line(seg, shapely.box(*g.walls[k])))[0]
    else:
        near = (c[i] + c[i + 1]) / 2.0
    obstacle = f"walls[{k}]" if k >= 0 else "the frame"
    note = (f"the course is tightest on segment {i} ({i} -> {i + 1}) near "
            f"({near[0] * 1000:.1f}, {near[1] * 1000:.1f}) mm, where it leaves "
            f"{side * 1000:.3f} mm between the ball and {obstacle}")
    j = room.tightest_hole()
    hole_margin = DEFAULT_HOLE_CLEARANCE
    if j is not None:
        hole_margin = rounded(float(room.hole[j]), DEFAULT_HOLE_CLEARANCE)
        if hole_margin < DEFAULT_HOLE_CLEARANCE:
            note += (f"; segment {j} passes {float(room.hole[j]) * 1000:.3f} mm from the edge of "
                     f"holes[{int(room.hole_index[j])}]")
    return CourseMargins(margin, hole_margin, note, tuple(blocked))


def _fit_problem(g: Geometry, p: np.ndarray, ball_radius: float) -> str | None:
    """Why a ball of ``ball_radius`` cannot rest with its centre at ``p``, or None."""
    if not bool(g.contains(p)):
        hw, hh = g.half
        return f"lies outside the playing area (x in +-{_fmt(hw)}, y in +-{_fmt(hh)} m)"
    if int(g.hole_at(p)) >= 0:
        return "lies over a hole"
    d = float(g.wall_distance(p))
    if d <= 0.0:
        return "lies on a wall"
    if d < ball_radius - 1e-9:
        return (f"leaves the ball no room: {_fmt(d * 1000)} mm from a wall or the frame, the "
                f"ball's radius is {_fmt(ball_radius * 1000)} mm")
    return None


def _yaml_lines(root) -> dict:
    """Line numbers (1-based) of a board file's fields and of their list items."""
    import yaml

    lines: dict = {}
    if not isinstance(root, yaml.MappingNode):
        return lines
    for key, value in root.value:
        k = str(key.value)
        lines[k] = key.start_mark.line + 1
        if isinstance(value, yaml.SequenceNode):
            for i, item in enumerate(value.value):
                lines[(k, i)] = item.start_mark.line + 1
    return lines


def _numbers(value, key: str, source: str, lines: dict) -> np.ndarray:
    """A board file's numeric field as a float array; a LayoutError naming the line otherwise."""

    def check(v, index: int | None) -> None:
        if isinstance(v, list | tuple):
            for item in v:
                check(item, index)
            return
        if isinstance(v, bool) or not isinstance(v, int | float):
            line = lines.get((key, index), lines.get(key, "?"))
            item = key if index is None else f"{key}[{index}]"
            raise LayoutError(f"{source}, line {line}: {item} holds {v!r}, which is not a number")

    if isinstance(value, list) and value and isinstance(value[0], list):
        for i, row in enumerate(value):
            check(row, i)
    else:
        check(value, None)
    try:
        return np.asarray(value, dtype=float)
    except ValueError:
        rows = [len(r) if isinstance(r, list) else 1 for r in value]
        raise LayoutError(f"{source}, line {lines.get(key, '?')}: the rows of {key} have "
                          f"different lengths {rows}") from None


def _builtin_files() -> dict:
    """``{name: resource}`` of the built-in grid layouts and metric boards."""
    out = {}
    for folder, suffixes in (("layouts", (".txt",)), ("boards", BOARD_SUFFIXES)):
        root = resources.files("maze") / folder
        if not root.is_dir():
            continue
        for p in root.iterdir():
            for suffix in suffixes:
                if p.name.endswith(suffix):
                    out[p.name[: -len(suffix)]] = p
    return out


def load_maze(spec: str | Path | Maze) -> Maze:
    """A maze from a built-in name, a layout or board file path, or a Maze (returned as is)."""
    if isinstance(spec, Maze):
        return spec
    if not isinstance(spec, str | Path):
        raise LayoutError(f"a maze must be a built-in name, a layout file path or a Maze, got "
                          f"{type(spec).__name__} {spec!r}")
    spec_str = str(spec)
    if spec_str in Maze.names():
        return Maze.named(spec_str)
    if Path(spec_str).suffix.lower() in (".txt", ".npy", ".png", *BOARD_SUFFIXES):
        return Maze.from_file(spec_str)
    raise LayoutError(
        f"unknown layout {spec_str!r}: not a built-in name ({', '.join(Maze.names())}) "
        "nor a .txt/.npy/.png/.yaml file"
    )
