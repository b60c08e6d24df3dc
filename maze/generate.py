"""Procedural layouts: seeded, always connected.

Grid layouts (:func:`generate`) come in three kinds, each carved on a lattice of corridor cells
``width`` cells wide separated by walls ``wall`` cells thick:

- ``backtracker``: a perfect maze (exactly one route between any two places), carved by a
  randomised depth-first search.
- ``braid``: a backtracker maze with dead ends opened into a neighbour, which adds loops.
- ``rooms``: a grid of rooms, each ``room`` lattice cells on a side, joined by doors along a
  random spanning tree plus a few extra doors.

The start is the top-left corridor cell and the goal the bottom-right one, as on a
hand-held labyrinth. Carving (:func:`carve`) and drawing the lattice at a resolution
(:func:`rasterise`) are separate steps, so one maze can be drawn at several cell sizes and
corridor widths.

Metric boards (:func:`board`) are real-size boards in metres: a perfect maze on a jittered
lattice drawn as wall strips 4-5 mm thick, a winding course along the maze's longest route, and
round holes beside the course.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from maze.geometry import STEEL_BALL_RADIUS, Geometry, point_segment_distance
from maze.layout import DEFAULT_CELL_SIZE, LayoutError, Maze

KINDS = ("backtracker", "braid", "rooms")
_STEPS = ((-1, 0), (1, 0), (0, -1), (0, 1))


@dataclass(frozen=True)
class Lattice:
    """A carved maze on a lattice of ``n_r x n_c`` corridor cells, before it is drawn.

    Attributes:
        kind: the generator that carved it.
        open_h: ``(n_r, n_c)`` bool, True where cell ``(r, c)`` opens to ``(r, c + 1)``.
        open_v: ``(n_r, n_c)`` bool, True where cell ``(r, c)`` opens to ``(r + 1, c)``.
        room: ``rooms`` only: room side in lattice cells (the pillars inside a room go), else 0.
    """

    kind: str
    open_h: np.ndarray
    open_v: np.ndarray
    room: int = 0

    @property
    def shape(self) -> tuple[int, int]:
        """``(n_r, n_c)`` lattice cells."""
        return self.open_h.shape  # type: ignore[return-value]


def generate(
    kind: str,
    rows: int,
    cols: int,
    seed: int | None = None,
    width: int = 1,
    loops: float = 0.5,
    room: int = 3,
    cell_size: float = DEFAULT_CELL_SIZE,
    rng: np.random.Generator | None = None,
    wall: int = 1,
) -> Maze:
    """A procedural layout of ``rows x cols`` cells (outer walls included).

    Args:
        kind: ``backtracker``, ``braid`` or ``rooms``.
        rows: grid height in cells, at least ``width + 2 * wall``.
        cols: grid width in cells, at least ``width + 2 * wall``.
        seed: seed of the generator (ignored when ``rng`` is given).
        width: corridor width in cells.
        loops: ``braid`` only: share of dead ends opened, in [0, 1].
        room: ``rooms`` only: room side in lattice cells.
        cell_size: metres per cell.
        rng: an explicit generator instead of ``seed``.
        wall: wall thickness in cells (the outer walls too). ``wall * cell_size`` should exceed
            a physics step's travel of the ball (PHYSICS.md: 4 mm or more).

    Returns:
        A connected Maze with start and goal set. With ``wall=1`` the layouts are the same,
        cell for cell, as before walls could be thicker.
    """
    if kind not in KINDS:
        raise LayoutError(f"unknown generator {kind!r}; known: {', '.join(KINDS)}")
    if int(width) != width or width < 1:
        raise LayoutError(f"corridor width must be a positive integer of cells, got {width}")
    if int(wall) != wall or wall < 1:
        raise LayoutError(f"wall thickness must be a positive integer of cells, got {wall}")
    width, wall = int(width), int(wall)
    pitch = width + wall
    n_r, n_c = (rows - wall) // pitch, (cols - wall) // pitch
    if n_r < 1 or n_c < 1:
        raise LayoutError(
            f"a {rows}x{cols} grid is too small for corridors {width} cell(s) wide between "
            f"walls {wall} cell(s) thick (need at least {pitch + wall}x{pitch + wall})"
        )
    if not 0.0 <= loops <= 1.0:
        raise LayoutError(f"loops must be in [0, 1], got {loops}")
    if int(room) != room or room < 1:
        raise LayoutError(f"room must be a positive integer, got {room}")
    rng = rng if rng is not None else np.random.default_rng(seed)
    lat = carve(kind, n_r, n_c, rng, loops=loops, room=int(room))
    name = f"{kind}-{rows}x{cols}-s{seed}" if seed is not None else f"{kind}-{rows}x{cols}"
    return lattice_maze(lat, width, wall, cell_size, name, {"generator": kind},
                        shape=(rows, cols))


def carve(kind: str, n_r: int, n_c: int, rng: np.random.Generator, loops: float = 0.5,
          room: int = 3) -> Lattice:
    """Carve a maze of ``kind`` on a lattice of ``n_r x n_c`` corridor cells.

    Args:
        kind: ``backtracker``, ``braid`` or ``rooms``.
        n_r: lattice rows (>= 1).
        n_c: lattice columns (>= 1).
        rng: the generator every random choice comes from.
        loops: ``braid`` only: share of dead ends opened, in [0, 1].
        room: ``rooms`` only: room side in lattice cells.
    """
    if kind not in KINDS:
        raise LayoutError(f"unknown generator {kind!r}; known: {', '.join(KINDS)}")
    if kind == "rooms":
        open_h, open_v = _rooms(n_r, n_c, room, rng)
    else:
        open_h, open_v = _backtracker(n_r, n_c, rng)
        if kind == "braid":
            _braid(open_h, open_v, loops, rng)
    open_h.setflags(write=False)  # a lattice may be drawn many times (and cached): keep it
    open_v.setflags(write=False)
    return Lattice(kind, open_h, open_v, room if kind == "rooms" else 0)


def rasterise(lat: Lattice, width: int, wall: int, shape: tuple[int, int] | None = None
              ) -> np.ndarray:
    """Draw a lattice maze as a wall grid: corridors ``width`` cells, walls ``wall`` cells.

    Vectorised (no loop over cells), so a 300 x 300-cell grid takes milliseconds.

    Args:
        lat: the carved maze.
        width: corridor width in cells.
        wall: wall thickness in cells.
        shape: ``(rows, cols)`` of the grid, at least the lattice's own
            ``wall + n * (width + wall)``; extra rows and columns at the bottom and right are
            wall.

    Returns:
        ``(rows, cols)`` bool, True for wall.
    """
    n_r, n_c = lat.shape
    pitch = width + wall
    need = (wall + n_r * pitch, wall + n_c * pitch)
    rows, cols = need if shape is None else shape
    if rows < need[0] or cols < need[1]:
        raise LayoutError(f"a {rows}x{cols} grid cannot hold a {n_r}x{n_c} lattice of "
                          f"corridors {width} and walls {wall} cells (needs {need[0]}x{need[1]})")
    open_h = lat.open_h.copy()
    open_h[:, -1] = False  # nothing to the right of the last column
    open_v = lat.open_v.copy()
    open_v[-1, :] = False
    pillar = np.zeros((n_r, n_c), dtype=bool)
    if lat.room:  # a room is one open box: no pillar where four cells of one room meet
        r = np.arange(n_r)[:, None]
        c = np.arange(n_c)[None, :]
        pillar = ((r + 1 < n_r) & (c + 1 < n_c) & (r // lat.room == (r + 1) // lat.room)
                  & (c // lat.room == (c + 1) // lat.room))
    i = np.arange(n_r * pitch)
    j = np.arange(n_c * pitch)
    ri, ci = i // pitch, j // pitch
    in_r, in_c = (i % pitch) < width, (j % pitch) < width
    cell_r, cell_c = ri[:, None], ci[None, :]
    free = np.where(
        in_r[:, None],
        np.where(in_c[None, :], True, open_h[cell_r, cell_c]),
        np.where(in_c[None, :], open_v[cell_r, cell_c], pillar[cell_r, cell_c]),
    )
    walls = np.ones((rows, cols), dtype=bool)
    walls[wall:wall + n_r * pitch, wall:wall + n_c * pitch] = ~free
    return walls


def lattice_maze(lat: Lattice, width: int, wall: int, cell_size: float, name: str,
                 meta: dict | None = None, shape: tuple[int, int] | None = None,
                 centred: bool = False) -> Maze:
    """A Maze of a carved lattice drawn at ``cell_size`` metres per cell (see :func:`rasterise`).

    Args:
        lat: the carved maze.
        width: corridor width in cells.
        wall: wall thickness in cells.
        cell_size: metres per cell.
        name: the maze's name.
        meta: the maze's notes.
        shape: ``(rows, cols)`` of the grid (default: just the lattice).
        centred: start and goal in the middle of the top-left and bottom-right corridor
            squares (where a ball fits even when cells are smaller than it), instead of in
            their outer corner cells (:func:`generate`'s convention).
    """
    n_r, n_c = lat.shape
    pitch = width + wall
    walls = rasterise(lat, width, wall, shape)
    k = width // 2 if centred else 0
    start = (wall + k, wall + k)
    k = width // 2 if centred else width - 1
    goal = (wall + (n_r - 1) * pitch + k, wall + (n_c - 1) * pitch + k)
    return Maze(walls, None, start, goal, cell_size, name, dict(meta or {}))


def _backtracker(n_r: int, n_c: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Randomised depth-first carving; returns open passages right (h) and down (v)."""
    open_h = np.zeros((n_r, n_c), dtype=bool)
    open_v = np.zeros((n_r, n_c), dtype=bool)
    seen = np.zeros((n_r, n_c), dtype=bool)
    stack = [(int(rng.integers(n_r)), int(rng.integers(n_c)))]
    seen[stack[0]] = True
    while stack:
        r, c = stack[-1]
        options = [
            (r + dr, c + dc)
            for dr, dc in _STEPS
            if 0 <= r + dr < n_r and 0 <= c + dc < n_c and not seen[r + dr, c + dc]
        ]
        if not options:
            stack.pop()
            continue
        nr, nc = options[int(rng.integers(len(options)))]
        _open(open_h, open_v, (r, c), (nr, nc))
        seen[nr, nc] = True
        stack.append((nr, nc))
    return open_h, open_v


def _open(open_h: np.ndarray, open_v: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> None:
    (r1, c1), (r2, c2) = sorted((a, b))
    if r1 == r2:
        open_h[r1, c1] = True
    else:
        open_v[r1, c1] = True


def _neighbours(open_h, open_v, r, c):
    n_r, n_c = open_h.shape
    out = []
    if c + 1 < n_c and open_h[r, c]:
        out.append((r, c + 1))
    if c > 0 and open_h[r, c - 1]:
        out.append((r, c - 1))
    if r + 1 < n_r and open_v[r, c]:
        out.append((r + 1, c))
    if r > 0 and open_v[r - 1, c]:
        out.append((r - 1, c))
    return out


def _braid(open_h, open_v, loops: float, rng: np.random.Generator) -> None:
    """Open a share of the dead ends into a neighbour they are not yet joined to."""
    n_r, n_c = open_h.shape
    cells = [(r, c) for r in range(n_r) for c in range(n_c)]
    for i in rng.permutation(len(cells)):
        r, c = cells[i]
        joined = _neighbours(open_h, open_v, r, c)
        if len(joined) != 1 or rng.random() >= loops:
            continue
        options = [
            (r + dr, c + dc)
            for dr, dc in _STEPS
            if 0 <= r + dr < n_r and 0 <= c + dc < n_c and (r + dr, c + dc) not in joined
        ]
        if options:
            _open(open_h, open_v, (r, c), options[int(rng.integers(len(options)))])


def _rooms(n_r: int, n_c: int, room: int, rng: np.random.Generator):
    """Rooms of ``room x room`` lattice cells; one door per spanning-tree edge, plus extras."""
    r_idx = np.arange(n_r)[:, None]
    c_idx = np.arange(n_c)[None, :]
    # Inside a room everything is open.
    open_h = np.broadcast_to((c_idx + 1 < n_c) & (c_idx // room == (c_idx + 1) // room),
                             (n_r, n_c)).copy()
    open_v = np.broadcast_to((r_idx + 1 < n_r) & (r_idx // room == (r_idx + 1) // room),
                             (n_r, n_c)).copy()
    g_r, g_c = -(-n_r // room), -(-n_c // room)  # rooms per column / row (ceil)
    # Doors: a spanning tree over rooms (random DFS), then ~25 % extra doors for loops.
    tree_h, tree_v = _backtracker(g_r, g_c, rng)
    extra = rng.random((2, g_r, g_c)) < 0.25
    for R in range(g_r):
        for C in range(g_c):
            if C + 1 < g_c and (tree_h[R, C] or extra[0, R, C]):
                rows = range(R * room, min((R + 1) * room, n_r))
                r = rows[int(rng.integers(len(rows)))]
                open_h[r, (C + 1) * room - 1] = True
            if R + 1 < g_r and (tree_v[R, C] or extra[1, R, C]):
                cols = range(C * room, min((C + 1) * room, n_c))
                c = cols[int(rng.integers(len(cols)))]
                open_v[(R + 1) * room - 1, c] = True
    return open_h, open_v


# ---------------------------------------------------------------------------- metric boards
BOARD_PITCH = 0.044  # m: mean lattice pitch of a generated board (a corridor of ~3 balls)
BOARD_JITTER = 0.004  # m: how far each inner lattice line moves from its regular place
WALL_THICKNESS = (0.004, 0.005)  # m: wall strips of a real board
HOLE_RADIUS = (0.007, 0.0075)  # m: round holes of a real board
HOLE_LAND = 0.0005  # m: floor kept between a hole's edge and a wall or another hole (at least)
HOLE_COURSE_GAP = 0.0015  # m: floor kept between a hole's edge and the course (at least)
HOLE_REACH = 0.028  # m: a hole's centre lies at most this far from the course ("beside" it)


def board(
    seed: int | None = None,
    size: tuple[float, float] = (0.276, 0.231),
    n_holes: tuple[int, int] = (24, 48),
    pitch: float = BOARD_PITCH,
    ball_radius: float = STEEL_BALL_RADIUS,
    rng: np.random.Generator | None = None,
    name: str | None = None,
) -> Maze:
    """A real-size metric board: wall strips, a winding course and holes beside it.

    A perfect maze is carved on a lattice of about ``pitch`` metres whose inner lines are
    jittered by up to 4 mm; each run of closed lattice edges becomes a wall strip 4-5 mm thick
    (the frame is implicit). The course runs through the cell centres along the maze's longest
    route (between the two ends of its tree's diameter), so it winds and passes dead ends.
    Holes of radius 7-7.5 mm are drawn beside it: centre within 28 mm of the course, edge at
    least 1.5 mm from it, at least 0.5 mm of floor to every wall, the frame and every other
    hole, and clear of the ball at the start and goal.

    Args:
        seed: seed of the generator (ignored when ``rng`` is given).
        size: ``(width, height)`` of the playing area, metres (0.1-1 m).
        n_holes: ``(low, high)``: the board gets a number of holes drawn in this range.
        pitch: mean lattice pitch, metres (the corridor is about ``pitch`` less a wall).
        ball_radius: the ball the course must fit, metres.
        rng: an explicit generator instead of ``seed``.
        name: a label (default ``board-s<seed>``).

    Returns:
        A metric Maze with start, goal and course.

    Raises:
        LayoutError: a size out of range, or fewer than ``n_holes[0]`` holes fit beside the
            course.
    """
    w, h = (float(v) for v in size)
    if not (0.1 <= w <= 1.0 and 0.1 <= h <= 1.0):
        raise LayoutError(f"a generated board is 0.1-1 m a side, got {w:g} x {h:g} m")
    lo, hi = (int(v) for v in n_holes)
    if not 0 <= lo <= hi:
        raise LayoutError(f"n_holes must be (low, high) with 0 <= low <= high, got {n_holes}")
    if not pitch >= 4 * ball_radius:
        raise LayoutError(f"pitch {pitch:g} m is too small for a ball of radius "
                          f"{ball_radius:g} m (need at least 4 radii)")
    rng = rng if rng is not None else np.random.default_rng(seed)
    n_c, n_r = max(2, round(w / pitch)), max(2, round(h / pitch))
    jit = min(BOARD_JITTER, 0.15 * min(w / n_c, h / n_r))
    xs = np.linspace(-w / 2, w / 2, n_c + 1)
    ys = np.linspace(h / 2, -h / 2, n_r + 1)  # row 0 at the top
    xs[1:-1] += rng.uniform(-jit, jit, n_c - 1)
    ys[1:-1] += rng.uniform(-jit, jit, n_r - 1)
    open_h, open_v = _backtracker(n_r, n_c, rng)

    # The longest route of the maze (both ends of its tree's diameter): it winds the most.
    path = _farthest_path(open_h, open_v, _farthest_path(open_h, open_v, (0, 0))[-1])
    course = np.array([((xs[c] + xs[c + 1]) / 2, (ys[r] + ys[r + 1]) / 2) for r, c in path])
    walls = _strips(open_h, open_v, xs, ys, rng)
    holes = _holes_beside(Geometry((w, h), walls), course, int(rng.integers(lo, hi + 1)), rng,
                          ball_radius)
    if len(holes) < lo:
        raise LayoutError(f"only {len(holes)} of at least {lo} holes fit beside the course of "
                          f"a {w:g} x {h:g} m board")
    label = name if name is not None else (f"board-s{seed}" if seed is not None else "board")
    m = Maze.from_geometry((w, h), walls, holes, course[0], course[-1], course, label,
                           ball_radius=ball_radius)
    g = m.geometry
    bad = np.flatnonzero(~g.segment_clear(course[:-1], course[1:], ball_radius + 1e-4,
                                          HOLE_LAND))
    if len(bad):  # cannot happen by construction; fail out loud rather than ship a bad board
        raise LayoutError(f"{label}: course segment {int(bad[0])} is not clear")
    return m


def _farthest_path(open_h: np.ndarray, open_v: np.ndarray, start: tuple[int, int]
                   ) -> list[tuple[int, int]]:
    """Lattice cells from ``start`` to the cell farthest from it along the maze (BFS)."""
    n_r, n_c = open_h.shape
    parent = {start: None}
    order = [start]
    k = 0
    while k < len(order):
        cell = order[k]
        k += 1
        for nxt in _neighbours(open_h, open_v, *cell):
            if nxt not in parent:
                parent[nxt] = cell
                order.append(nxt)
    path = [order[-1]]
    while parent[path[-1]] is not None:
        path.append(parent[path[-1]])
    return path[::-1]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges of the True runs of a 1-D bool array."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(padded)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                    strict=True))


def _strips(open_h, open_v, xs, ys, rng: np.random.Generator) -> np.ndarray:
    """Wall strips ``(K, 4)`` along the closed inner lattice edges, one per straight run, each
    4-5 mm thick (rounded to 0.1 mm) and long enough to meet its neighbours at the corners."""
    n_r, n_c = open_h.shape
    hw, hh = xs[-1], ys[0]
    out = []
    for c in range(n_c - 1):  # vertical lines between columns c and c + 1
        for r0, r1 in _runs(~open_h[:, c]):
            t = round(float(rng.uniform(*WALL_THICKNESS)), 4)
            out.append([xs[c + 1] - t / 2, ys[r1] - t / 2, xs[c + 1] + t / 2, ys[r0] + t / 2])
    for r in range(n_r - 1):  # horizontal lines between rows r and r + 1
        for c0, c1 in _runs(~open_v[r, :]):
            t = round(float(rng.uniform(*WALL_THICKNESS)), 4)
            out.append([xs[c0] - t / 2, ys[r + 1] - t / 2, xs[c1] + t / 2, ys[r + 1] + t / 2])
    walls = np.array(out, dtype=float).reshape(-1, 4)
    walls[:, [0, 2]] = np.clip(walls[:, [0, 2]], -hw, hw)
    walls[:, [1, 3]] = np.clip(walls[:, [1, 3]], -hh, hh)
    return walls


def polyline_distance(points, polyline) -> np.ndarray:
    """Exact distance from points ``(P, 2)`` to a polyline ``(M, 2)``, metres ``(P,)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(polyline, dtype=float).reshape(-1, 2)
    if len(c) == 1:
        return np.hypot(*(p - c[0]).T)
    n, s = len(p), len(c) - 1
    d = point_segment_distance(np.repeat(p, s, axis=0), np.tile(c[:-1], (n, 1)),
                               np.tile(c[1:], (n, 1)))
    return d.reshape(n, s).min(axis=1)


def _holes_beside(g: Geometry, course: np.ndarray, count: int, rng: np.random.Generator,
                  ball_radius: float, batches: int = 60) -> np.ndarray:
    """Up to ``count`` round holes ``(N, 3)`` beside ``course`` on the walls-only board ``g``
    (rules in :func:`board`), drawn uniformly near the course."""
    lo = course.min(axis=0) - HOLE_REACH
    hi = course.max(axis=0) + HOLE_REACH
    hw, hh = g.half
    lo, hi = np.maximum(lo, (-hw, -hh)), np.minimum(hi, (hw, hh))
    ends = course[[0, -1]]
    holes: list[tuple[float, float, float]] = []
    for _ in range(batches):
        if len(holes) >= count:
            break
        p = rng.uniform(lo, hi, size=(256, 2))
        rad = np.round(rng.uniform(*HOLE_RADIUS, size=256), 4)
        dc = polyline_distance(p, course)
        ok = (g.wall_distance(p) >= rad + HOLE_LAND) & (dc >= rad + HOLE_COURSE_GAP)
        ok &= dc <= HOLE_REACH
        ok &= np.hypot(*(p[:, None, :] - ends[None]).transpose(2, 0, 1)).min(axis=1) >= (
            rad + ball_radius + 0.002)
        for k in np.flatnonzero(ok):
            x, y, r = float(p[k, 0]), float(p[k, 1]), float(rad[k])
            if all(math.hypot(x - a, y - b) >= r + q + HOLE_LAND for a, b, q in holes):
                holes.append((round(x, 5), round(y, 5), r))
                if len(holes) >= count:
                    break
    return np.array(holes, dtype=float).reshape(-1, 3)
