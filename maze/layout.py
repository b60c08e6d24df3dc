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
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

logger = logging.getLogger(__name__)

WALL, FREE, START, GOAL, HOLE = "#", ".", "S", "G", "O"
_CHARS = {WALL, FREE, START, GOAL, HOLE}
DEFAULT_CELL_SIZE = 0.02  # metres; a 12x12 layout is then 24 cm wide, like a hand-held labyrinth


class LayoutError(ValueError):
    """A layout (text, array, image or file) that cannot be turned into a maze."""


Cell = tuple[int, int]


def _as_cell(value, what: str) -> Cell | None:
    if value is None:
        return None
    arr = np.asarray(value).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
        raise LayoutError(f"{what} must be a (row, col) pair of integers, got {value!r}")
    return int(arr[0]), int(arr[1])


@dataclass(frozen=True, eq=False)
class Maze:
    """A board layout on a grid.

    Attributes:
        walls: ``(H, W)`` bool, True where a wall block stands.
        holes: ``(H, W)`` bool, True where the board has a hole the ball falls into.
        start: ``(row, col)`` of the start cell, or None (the env then draws one).
        goal: ``(row, col)`` of the goal cell, or None (the env then draws one).
        cell_size: edge of a square cell, metres.
        name: a label for pictures and logs.
        meta: the header of a text layout (``key: value`` pairs) and any other notes.
    """

    walls: np.ndarray
    holes: np.ndarray
    start: Cell | None = None
    goal: Cell | None = None
    cell_size: float = DEFAULT_CELL_SIZE
    name: str = "maze"
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        walls = np.asarray(self.walls)
        holes = np.zeros_like(walls, dtype=bool) if self.holes is None else np.asarray(self.holes)
        if walls.ndim != 2 or walls.shape[0] < 1 or walls.shape[1] < 1:
            raise LayoutError(f"walls must be a 2-D array, got shape {walls.shape}")
        if holes.shape != walls.shape:
            raise LayoutError(f"holes shape {holes.shape} differs from walls shape {walls.shape}")
        for arr, what in ((walls, "walls"), (holes, "holes")):
            if arr.dtype != bool and not np.isin(arr, (0, 1)).all():
                bad = arr[~np.isin(arr, (0, 1))].reshape(-1)[0].item()
                raise LayoutError(f"{what} must be boolean or 0/1, found value {bad!r}")
        walls = walls.astype(bool).copy()
        holes = holes.astype(bool).copy() & ~walls
        if not np.isfinite(self.cell_size) or self.cell_size <= 0:
            raise LayoutError(
                f"cell_size must be a positive number of metres, got {self.cell_size}"
            )
        free = ~walls & ~holes
        if not free.any():
            raise LayoutError(f"layout {self.name!r} has no free cell")
        walls.setflags(write=False)
        holes.setflags(write=False)
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "holes", holes)
        object.__setattr__(self, "cell_size", float(self.cell_size))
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

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(H, W)`` in cells."""
        return self.walls.shape  # type: ignore[return-value]

    @property
    def size_m(self) -> tuple[float, float]:
        """Board size ``(width, height)`` in metres."""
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
        """Whether world point(s) lie on the board (inside its outer edge)."""
        rc = self.world_to_cell(xy)
        h, w = self.shape
        inside = (rc[..., 0] >= 0) & (rc[..., 0] < h) & (rc[..., 1] >= 0) & (rc[..., 1] < w)
        return bool(inside) if inside.ndim == 0 else inside

    def is_free_point(self, xy) -> bool:
        """True when a world point lies on the board in a free cell."""
        if not self.contains(xy):
            return False
        r, c = self.world_to_cell(xy)
        return bool(self.free[r, c])

    # ------------------------------------------------------------------ images
    def raster(self, px_per_cell: int = 8) -> np.ndarray:
        """Overhead image of the board, ``(H * p, W * p)`` uint8.

        255 is free floor, 128 a hole, 0 a wall: the map the planners look at.
        """
        p = int(px_per_cell)
        if p < 1:
            raise LayoutError(f"px_per_cell must be a positive integer, got {px_per_cell}")
        img = np.full(self.shape, 255, dtype=np.uint8)
        img[self.holes] = 128
        img[self.walls] = 0
        return np.kron(img, np.ones((p, p), dtype=np.uint8))

    def distance_map(self, px_per_cell: int = 10) -> np.ndarray:
        """Distance from each raster pixel centre to the nearest wall, hole or board edge.

        Returns:
            ``(H * p, W * p)`` float32 metres; 0 inside walls and holes. A point whose value is
            at least the ball radius can hold the ball's centre without touching a wall.
        """
        import cv2

        key = ("distance_map", int(px_per_cell))
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            free = (self.raster(px_per_cell) == 255).astype(np.uint8)
            free = np.pad(free, 1)  # the board edge blocks too
            dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
            # distanceTransform measures to the nearest blocked pixel's centre; its edge is half a
            # pixel nearer, so subtract that to stay conservative.
            dist = np.maximum(dist - 0.5, 0.0).astype(np.float32)
            dist *= np.float32(self.cell_size / px_per_cell)
            dist.setflags(write=False)
            cache[key] = dist
        return cache[key]

    def clearance_at(self, xy, px_per_cell: int = 10) -> np.ndarray:
        """Distance (metres) from world point(s) to the nearest wall, hole or edge; 0 off-board."""
        xy = np.asarray(xy, dtype=float)
        dist = self.distance_map(px_per_cell)
        h, w = dist.shape
        scale = px_per_cell / self.cell_size
        col = np.floor(xy[..., 0] * scale + w / 2.0).astype(int)
        row = np.floor(h / 2.0 - xy[..., 1] * scale).astype(int)
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.zeros(np.shape(row), dtype=np.float32)
        out[inside] = dist[row[inside], col[inside]]
        return out

    def segment_clear(self, a, b, clearance: float, px_per_cell: int = 10) -> bool:
        """True when a ball centre keeping ``clearance`` metres can travel straight from a to b."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        step = self.cell_size / px_per_cell / 2.0
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        return bool(np.all(self.clearance_at(pts, px_per_cell) >= clearance))

    def to_ascii(self) -> str:
        """The layout as text in the format :meth:`from_ascii` reads (header included)."""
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

    def with_start_goal(self, start: Cell | None, goal: Cell | None) -> Maze:
        """A copy with another start and goal cell."""
        return Maze(self.walls, self.holes, start, goal, self.cell_size, self.name, dict(self.meta))

    def __repr__(self) -> str:
        h, w = self.shape
        return (
            f"Maze({self.name!r}, {h}x{w} cells of {self.cell_size * 100:g} cm, "
            f"start={self.start}, goal={self.goal}, holes={int(self.holes.sum())})"
        )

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
        walls = np.asarray(walls)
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
        """Load a layout: ``.txt`` (ascii), ``.npy`` (bool / 0-1 walls) or ``.png`` (dark = wall).

        Args:
            path: the file.
            cell_size: metres per cell; overrides a text header. Default 0.02 for images/arrays.
        """
        path = Path(path)
        if not path.is_file():
            raise LayoutError(f"{path}: no such layout file")
        suffix = path.suffix.lower()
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
        raise LayoutError(f"{path}: unknown layout format {suffix!r} (use .txt, .npy or .png)")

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
        """Names of the built-in layouts (``maze/layouts/*.txt``)."""
        folder = resources.files("maze") / "layouts"
        return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".txt"))

    @classmethod
    def named(cls, name: str) -> Maze:
        """A built-in layout by name; see :meth:`names`."""
        known = cls.names()
        if name not in known:
            raise LayoutError(f"unknown layout {name!r}; built-in layouts: {', '.join(known)}")
        res = resources.files("maze") / "layouts" / f"{name}.txt"
        return cls.from_ascii(res.read_text(encoding="utf-8"), name=name, source=f"{name}.txt")


def load_maze(spec: str | Path | Maze) -> Maze:
    """A maze from a built-in name, a layout file path, or a Maze (returned as is)."""
    if isinstance(spec, Maze):
        return spec
    spec_str = str(spec)
    if spec_str in Maze.names():
        return Maze.named(spec_str)
    if Path(spec_str).suffix.lower() in (".txt", ".npy", ".png"):
        return Maze.from_file(spec_str)
    raise LayoutError(
        f"unknown layout {spec_str!r}: not a built-in name ({', '.join(Maze.names())}) "
        "nor a .txt/.npy/.png file"
    )
