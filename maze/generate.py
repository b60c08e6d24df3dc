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

from maze.geometry import STEEL_BALL_RADIUS, Geometry
from maze.layout import DEFAULT_CELL_SIZE, LayoutError, Maze, course_margins
from maze.measure import polyline_distance  # noqa: F401  (kept importable from here)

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


# ---------------------------------------------------------------------------- hard boards
HARD_NARROW_D = (1.34, 1.6)  # ball diameters: the narrow corridors of a hard board
HARD_WIDE_D = (1.95, 2.44)  # ... and the wide ones (room for a hole beside or beyond a turn)
HARD_MEAN_D = (1.55, 2.15)  # mean corridor width of a lattice that suits the board
HARD_WALL = (0.004, 0.005)  # m: wall strips, one thickness per lattice line (0.1 mm steps)
HARD_LINE = (0.0080, 0.0090)  # m: a straight run of the course keeps this from one side wall
HARD_TURN_GAP = (0.0032, 0.0048)  # m: from a turn's corner to the edge of the hole beyond it
HARD_SIDE_GAP = 0.0012  # m: least floor between the course and a hole beside a straight
HARD_ROOM = (0.00022, 0.00038)  # m: what a passage leaves the ball a side
HARD_HOLES = (35, 50)  # holes per board (at least, at most)
HARD_TURN_HOLES = 15  # at least this many holes just beyond a turn
HARD_PASSAGES = (2, 3)  # passages per board (0.2-0.4 mm a side)
HARD_COURSE_M = (1.8, 2.2)  # m: the course's length
HARD_WAYPOINTS = (60, 80)  # the course's waypoints (one per lattice cell it runs through)
HARD_ATTEMPTS = 60  # lattices tried before a board is given up (a count, never a time)
BACKBITE_MOVES = 60  # moves of the random Hamiltonian path per lattice cell


def hard_board(
    seed: int | None = None,
    size: tuple[float, float] = (0.276, 0.231),
    *,
    rng: np.random.Generator | None = None,
    name: str | None = None,
    ball_radius: float = STEEL_BALL_RADIUS,
    attempts: int = HARD_ATTEMPTS,
) -> Maze:
    """A real-size board as hard as a competition labyrinth.

    The board is a lattice of corridors, each column and row of its own width (narrow ones of
    1.34-1.6 ball diameters, wide ones of 1.95-2.44), between wall strips 4-5 mm thick. The
    course follows most of a random Hamiltonian path of the lattice (a backbite random walk,
    Mansfield's move, from a serpentine), so it winds through the whole board with 60-80
    waypoints (one per cell) over 1.8-2.2 m; the cells it leaves out become dead ends, opened
    preferably straight on beyond a turn (where an overshooting ball goes). Each straight run of
    the course keeps 8-9 mm from one of its side walls, the side that leaves room beyond the
    turns at its ends; the wide corridors go where the most turns need room. Then:

    - holes of radius 7-7.5 mm just beyond the turns, on their outer side, their edge
      3.2-4.8 mm from the corner, straight on or up to 45 degrees towards the outside (at least
      :data:`HARD_TURN_HOLES` of them);
    - 2-3 passages: gates across a straight that leave the ball 0.22-0.38 mm a side;
    - more holes beside the course (edge at least 1.2 mm from it, centre within 28 mm), 35-50
      in all, 0.5 mm of floor from every wall and every other hole;
    - start and goal at the course's ends; the plan margins the course leaves open
      (:func:`maze.layout.course_margins`).

    A lattice that cannot hold all of this is dropped and the next one drawn, up to
    ``attempts`` times; the result depends on the seed only.

    Args:
        seed: seed of the generator (ignored when ``rng`` is given).
        size: ``(width, height)`` of the playing area, metres: about 0.05-0.08 m^2 hold such a
            course (0.2 x 0.3 m and 0.3 x 0.3 m do, 0.2 x 0.2 m does not).
        rng: an explicit generator instead of ``seed``.
        name: a label (default ``hard-s<seed>``).
        ball_radius: the ball, metres (corridor widths are in its diameters).
        attempts: lattices tried.

    Returns:
        A metric Maze with start, goal, course and ``meta`` (``generator``, ``lattice``,
        ``attempt``, ``passages``: the rooms a side, m).

    Raises:
        LayoutError: a size that cannot hold such a course, or no lattice of ``attempts`` that
            holds it.
    """
    w, h = (float(v) for v in size)
    if not (0.1 <= w <= 1.0 and 0.1 <= h <= 1.0):
        raise LayoutError(f"a generated board is 0.1-1 m a side, got {w:g} x {h:g} m")
    rng = rng if rng is not None else np.random.default_rng(seed)
    dims = _hard_dims(w, h, 2.0 * ball_radius)
    if not dims:
        raise LayoutError(
            f"a {w:g} x {h:g} m board cannot hold a hard course: no lattice of corridors "
            f"{HARD_MEAN_D[0]:g}-{HARD_MEAN_D[1]:g} ball diameters wide on average has room for "
            f"{HARD_COURSE_M[0]:g} m of course in {HARD_WAYPOINTS[0]}-{HARD_WAYPOINTS[1]} cells")
    label = name if name is not None else (f"hard-s{seed}" if seed is not None else "hard")
    why: dict[str, int] = {}
    for attempt in range(int(attempts)):
        n_c, n_r = dims[int(rng.integers(len(dims)))]
        out = _hard_attempt(rng, (w, h), n_r, n_c, ball_radius, label)
        if isinstance(out, str):
            why[out] = why.get(out, 0) + 1
            continue
        out.meta.update({"generator": "hard", "seed": seed, "attempt": attempt})
        return out
    raise LayoutError(f"{label}: no lattice of {attempts} held a hard course on a {w:g} x {h:g} m "
                      f"board ({', '.join(f'{k}: {v}' for k, v in sorted(why.items()))})")


def _hard_dims(w: float, h: float, ball_d: float) -> list[tuple[int, int]]:
    """``(n_c, n_r)`` lattices whose mean corridor suits a hard board of ``w x h`` metres."""
    t = sum(HARD_WALL) / 2.0

    def ok(n: int, side: float) -> bool:
        mean = (side - (n - 1) * t) / n
        return HARD_MEAN_D[0] * ball_d <= mean <= HARD_MEAN_D[1] * ball_d

    out = []
    for n_c in range(2, 40):
        for n_r in range(2, 40):
            if not (ok(n_c, w) and ok(n_r, h)):
                continue
            pitch = (w / n_c + h / n_r) / 2.0
            if n_c * n_r >= HARD_WAYPOINTS[0] and (min(n_c * n_r, HARD_WAYPOINTS[1]) - 1) * \
                    pitch >= HARD_COURSE_M[0] + 0.05:
                out.append((n_c, n_r))
    return out


def _hamiltonian(n_r: int, n_c: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """A random Hamiltonian path of the ``n_r x n_c`` lattice: a serpentine shuffled by
    backbite moves (add an edge from an end to a lattice neighbour, drop the edge that closes
    the cycle)."""
    path = [(r, c if r % 2 == 0 else n_c - 1 - c) for r in range(n_r) for c in range(n_c)]
    for _ in range(BACKBITE_MOVES * n_r * n_c):
        if rng.random() < 0.5:
            path.reverse()
        r, c = path[-1]
        dr, dc = _STEPS[int(rng.integers(4))]
        x = (r + dr, c + dc)
        if not (0 <= x[0] < n_r and 0 <= x[1] < n_c) or x == path[-2]:
            continue
        i = path.index(x)
        path[i + 1:] = path[i + 1:][::-1]
    return path


def _split_widths(n: int, total: float, scores: np.ndarray, rng: np.random.Generator,
                  ball_d: float) -> np.ndarray | None:
    """``n`` corridor widths summing to ``total`` metres, wide ones where ``scores`` are
    highest; None when narrow and wide widths cannot make the total."""
    nlo, nhi = (v * ball_d for v in HARD_NARROW_D)
    wlo, whi = (v * ball_d for v in HARD_WIDE_D)
    fits = [k for k in range(n + 1)
            if k * wlo + (n - k) * nlo <= total <= k * whi + (n - k) * nhi]
    if not fits:
        return None
    k = max(fits)
    if k - 1 in fits and rng.random() < 0.5:
        k -= 1
    order = np.argsort(-(scores + rng.random(n) * 0.5), kind="stable")
    wide = np.zeros(n, dtype=bool)
    wide[order[:k]] = True
    lo, hi = np.where(wide, wlo, nlo), np.where(wide, whi, nhi)
    base = rng.uniform(lo, hi)
    a, b = -1.0, 1.0  # the shift that makes the clipped widths sum to the total (bisection)
    for _ in range(60):
        mid = (a + b) / 2.0
        a, b = (mid, b) if np.clip(base + mid, lo, hi).sum() < total else (a, mid)
    return np.clip(base + (a + b) / 2.0, lo, hi)


def _lines(n: int, side: float, widths: np.ndarray, thick: np.ndarray) -> np.ndarray:
    """Lattice line positions ``(n + 1,)`` from ``-side / 2``: corridor ``k`` lies between
    lines ``k`` and ``k + 1``, less half of each line's thickness."""
    pos = np.zeros(n + 1)
    pos[0] = -side / 2.0
    for k in range(n):
        pos[k + 1] = pos[k] + thick[k] / 2.0 + widths[k] + thick[k + 1] / 2.0
    pos[-1] = side / 2.0
    return np.round(pos, 5)


def _hard_attempt(rng: np.random.Generator, size: tuple[float, float], n_r: int, n_c: int,
                  ball_radius: float, label: str) -> Maze | str:
    """One lattice of :func:`hard_board`: the board, or why it failed (a short reason)."""
    w, h = size
    ball_d = 2.0 * ball_radius
    ham = _hamiltonian(n_r, n_c, rng)
    n = len(ham)
    pitch = (w / n_c + h / n_r) / 2.0
    want = float(rng.uniform(HARD_COURSE_M[0] + 0.1, HARD_COURSE_M[1] - 0.1))
    k = int(np.clip(round(want / (0.95 * pitch)) + 1, HARD_WAYPOINTS[0], min(n, HARD_WAYPOINTS[1])))
    i0 = int(rng.integers(n - k + 1))
    cells = ham[i0:i0 + k]
    step = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(cells[:-1], cells[1:], strict=True)]
    turns = [j for j in range(1, k - 1) if step[j - 1] != step[j]]
    # runs: (first cell, last cell) of each straight stretch
    cuts = [0, *turns, k - 1]
    runs = list(zip(cuts[:-1], cuts[1:], strict=True))

    # the widest corridors where the most turns need room beyond the corner
    col_score, row_score = np.zeros(n_c), np.zeros(n_r)
    for j in turns:
        r, c = cells[j]
        if step[j][0] != 0:  # leaves vertically: the column needs room
            col_score[c] += 1.0
            row_score[r] += 0.5
        else:
            row_score[r] += 1.0
            col_score[c] += 0.5
    tx = np.r_[0.0, np.round(rng.uniform(*HARD_WALL, n_c - 1), 4), 0.0]
    ty = np.r_[0.0, np.round(rng.uniform(*HARD_WALL, n_r - 1), 4), 0.0]
    wx = _split_widths(n_c, w - tx.sum(), col_score, rng, ball_d)
    wy = _split_widths(n_r, h - ty.sum(), row_score, rng, ball_d)
    if wx is None or wy is None:
        return "widths"
    xs = _lines(n_c, w, wx, tx)
    ys = -_lines(n_r, h, wy, ty)  # row 0 at the top
    col = np.stack([xs[:-1] + tx[:-1] / 2, xs[1:] - tx[1:] / 2], axis=1)  # (n_c, 2) x band
    row = np.stack([ys[1:] + ty[1:] / 2, ys[:-1] - ty[:-1] / 2], axis=1)  # (n_r, 2) y band

    # the maze: the course, then the cells it leaves out as dead ends
    open_h = np.zeros((n_r, n_c), dtype=bool)
    open_v = np.zeros((n_r, n_c), dtype=bool)
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        _open(open_h, open_v, a, b)
    joined = set(cells)
    ahead = {}  # the cell straight on beyond each turn: where an alcove catches an overshoot
    for j in turns:
        ahead[(cells[j][0] + step[j - 1][0], cells[j][1] + step[j - 1][1])] = cells[j]
    tails = [ham[:i0][::-1], ham[i0 + k:]]
    for tail in tails:
        j = 0
        while j < len(tail):
            piece = tail[j:j + int(rng.integers(1, 4))]
            j += len(piece)
            for a, b in zip(piece[:-1], piece[1:], strict=True):
                _open(open_h, open_v, a, b)
            best, edge = -1.0, None
            for cell in piece:
                for dr, dc in _STEPS:
                    nb = (cell[0] + dr, cell[1] + dc)
                    if nb not in joined:
                        continue
                    score = rng.random() + (2.0 if ahead.get(cell) == nb else 0.0)
                    if score > best:
                        best, edge = score, (cell, nb)
            if edge is None:
                return "dead ends"
            _open(open_h, open_v, *edge)
            joined.update(piece)

    # each run's line: along one side wall, the side that leaves room beyond its turns
    def unit(s: tuple[int, int]) -> np.ndarray:
        return np.array([s[1], -s[0]], dtype=float)  # lattice step -> world direction

    line = []
    for j, (a, b) in enumerate(runs):
        horizontal = step[a][0] == 0
        axis = 1 if horizontal else 0
        want_lo = []
        if j > 0:  # leaves a turn: keep away from the wall straight on beyond it
            want_lo.append(unit(step[a - 1])[axis] > 0)
        if j < len(runs) - 1:  # comes to a turn: keep to the side it turns to
            want_lo.append(unit(step[b])[axis] < 0)
        lo = want_lo[0] if len(want_lo) == 1 or want_lo[0] == want_lo[1] or rng.random() < 0.6 \
            else want_lo[1]
        band = row[cells[a][0]] if horizontal else col[cells[a][1]]
        off = round(float(rng.uniform(*HARD_LINE)), 5)
        line.append(round(band[0] + off if lo else band[1] - off, 5))
    pts = np.zeros((k, 2))
    for j, (r, c) in enumerate(cells):
        pts[j] = ((col[c, 0] + col[c, 1]) / 2, (row[r, 0] + row[r, 1]) / 2)
    for j, (a, b) in enumerate(runs):
        axis = 1 if step[a][0] == 0 else 0
        pts[a:b + 1, axis] = line[j]
    course = np.round(pts, 5)
    length = float(np.hypot(*np.diff(course, axis=0).T).sum())
    if not HARD_COURSE_M[0] <= length <= HARD_COURSE_M[1]:
        return "course length"

    walls = _hard_strips(open_h, open_v, xs, ys, tx, ty)
    gates, rooms = _gates(rng, cells, step, turns, course, open_h, open_v, xs, ys, tx, ty,
                          ball_radius)
    if len(gates) < HARD_PASSAGES[0] * 2:
        return "passages"
    walls = np.vstack([walls, gates])
    g0 = Geometry(size, walls)
    holes = _turn_holes(g0, course, turns, rng, ball_radius)
    if len(holes) < HARD_TURN_HOLES:
        return "turn holes"
    total = int(rng.integers(HARD_HOLES[0] + 3, HARD_HOLES[1] - 1))
    holes = _side_holes(g0, course, holes, total, rng, ball_radius)
    if len(holes) < HARD_HOLES[0]:
        return "holes"
    g = Geometry(size, walls, holes, course=course)
    rule = course_margins(g, ball_radius)
    m = Maze.from_geometry(size, walls, holes, course[0], course[-1], course, label,
                           ball_radius=ball_radius, margin=rule.margin,
                           hole_margin=rule.hole_margin)
    m.meta.update({"lattice": [n_r, n_c], "passages": rooms})
    return m


def _hard_strips(open_h, open_v, xs, ys, tx, ty) -> np.ndarray:
    """Wall strips ``(K, 4)`` along the closed inner lattice edges, one per straight run, each
    as thick as its lattice line and reaching across the lines it meets."""
    n_r, n_c = open_h.shape
    out = []
    for c in range(n_c - 1):  # vertical line c + 1, between columns c and c + 1
        for r0, r1 in _runs(~open_h[:, c]):
            out.append([xs[c + 1] - tx[c + 1] / 2, ys[r1] - ty[r1] / 2,
                        xs[c + 1] + tx[c + 1] / 2, ys[r0] + ty[r0] / 2])
    for r in range(n_r - 1):  # horizontal line r + 1, between rows r and r + 1
        for c0, c1 in _runs(~open_v[r, :]):
            out.append([xs[c0] - tx[c0] / 2, ys[r + 1] - ty[r + 1] / 2,
                        xs[c1] + tx[c1] / 2, ys[r + 1] + ty[r + 1] / 2])
    walls = np.round(np.array(out, dtype=float).reshape(-1, 4), 5)
    hw, hh = xs[-1], ys[0]
    walls[:, [0, 2]] = np.clip(walls[:, [0, 2]], -hw, hw)
    walls[:, [1, 3]] = np.clip(walls[:, [1, 3]], -hh, hh)
    return walls


def _gates(rng, cells, step, turns, course, open_h, open_v, xs, ys, tx, ty,
           ball_radius: float) -> tuple[np.ndarray, list[float]]:
    """Passages: across a straight of the course, two stubs from the side walls leave the ball
    :data:`HARD_ROOM` a side; 2-3 of them, spread along the course. Returns the stub
    rectangles ``(2 P, 4)`` and each passage's room a side (m)."""
    n_r, n_c = open_h.shape
    k = len(cells)
    turned = set(turns)
    cand = []
    for j in range(2, k - 2):
        if j in turned or j - 1 in turned or j + 1 in turned:
            continue
        r, c = cells[j]
        if step[j][0] == 0:  # horizontal: walls above and below, not the frame
            ok = 0 < r < n_r - 1 and not open_v[r - 1, c] and not open_v[r, c]
        else:
            ok = 0 < c < n_c - 1 and not open_h[r, c - 1] and not open_h[r, c]
        if ok:
            cand.append(j)
    count = int(rng.integers(HARD_PASSAGES[0], HARD_PASSAGES[1] + 1))
    chosen = []
    for part in np.array_split(np.arange(k), count):
        mine = [j for j in cand if part[0] <= j <= part[-1] and j not in chosen]
        if mine:
            chosen.append(mine[int(rng.integers(len(mine)))])
    rects, rooms = [], []
    for j in sorted(chosen):
        r, c = cells[j]
        room = round(float(rng.uniform(*HARD_ROOM)), 5)
        half = ball_radius + room
        t = round(float(rng.uniform(*HARD_WALL)), 4) / 2.0
        x, y = course[j]
        if step[j][0] == 0:
            rects += [[x - t, ys[r + 1] - ty[r + 1] / 2, x + t, y - half],
                      [x - t, y + half, x + t, ys[r] + ty[r] / 2]]
        else:
            rects += [[xs[c] - tx[c] / 2, y - t, x - half, y + t],
                      [x + half, y - t, xs[c + 1] + tx[c + 1] / 2, y + t]]
        rooms.append(room)
    return np.round(np.array(rects, dtype=float).reshape(-1, 4), 6), rooms


def _free_for_hole(g: Geometry, course: np.ndarray, holes: list, p: np.ndarray,
                   rad: np.ndarray, ball_radius: float) -> np.ndarray:
    """Which candidate holes (centres ``(P, 2)``, radii ``(P,)``) keep floor from the walls,
    from the holes placed so far and from the ball at the start and goal."""
    ok = g.wall_distance(p) >= rad + HOLE_LAND
    ends = course[[0, -1]]
    ok &= np.hypot(*(p[:, None, :] - ends[None]).transpose(2, 0, 1)).min(axis=1) >= (
        rad + ball_radius + 0.002)
    if holes:
        q = np.asarray(holes)
        gap = np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1]) \
            - rad[:, None] - q[None, :, 2]
        ok &= gap.min(axis=1) >= HOLE_LAND
    return ok


def _turn_holes(g: Geometry, course: np.ndarray, turns: list[int], rng: np.random.Generator,
                ball_radius: float, tries: int = 32) -> list:
    """A hole just beyond each turn where one fits (rules in :func:`hard_board`)."""
    holes: list[tuple[float, float, float]] = []
    for j in rng.permutation(turns):
        corner = course[j]
        d_in = course[j] - course[j - 1]
        d_out = course[j + 1] - course[j]
        d_in, d_out = d_in / np.hypot(*d_in), d_out / np.hypot(*d_out)
        theta = np.radians(rng.uniform(0.0, 45.0, tries))
        rad = np.round(rng.uniform(*HOLE_RADIUS, tries), 4)
        gap = rng.uniform(*HARD_TURN_GAP, tries)
        p = corner + (rad + gap)[:, None] * (np.cos(theta)[:, None] * d_in
                                            - np.sin(theta)[:, None] * d_out)
        p = np.round(p, 5)
        edge = np.hypot(*(p - corner).T) - rad
        ok = (edge >= HARD_TURN_GAP[0] - 1e-4) & (edge <= HARD_TURN_GAP[1] + 1e-4)
        ok &= polyline_distance(p, course) >= np.hypot(*(p - corner).T) - 1e-9
        ok &= _free_for_hole(g, course, holes, p, rad, ball_radius)
        if ok.any():
            i = int(np.argmax(ok))
            holes.append((float(p[i, 0]), float(p[i, 1]), float(rad[i])))
    return holes


def _side_holes(g: Geometry, course: np.ndarray, holes: list, count: int,
                rng: np.random.Generator, ball_radius: float, batches: int = 40) -> np.ndarray:
    """More holes up to ``count``: most right beside the course (edge 1.2-7 mm from it), the
    rest anywhere within :data:`HOLE_REACH` of it."""
    holes = list(holes)
    seg = np.diff(course, axis=0)
    length = np.hypot(*seg.T)
    cum = np.r_[0.0, np.cumsum(length)]
    hw, hh = g.half
    for _ in range(batches):
        if len(holes) >= count:
            break
        m = 128
        rad = np.round(rng.uniform(*HOLE_RADIUS, m), 4)
        s = rng.uniform(0.0, cum[-1], m)
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        t = (s - cum[i]) / length[i]
        normal = np.stack([-seg[i, 1], seg[i, 0]], axis=1) / length[i][:, None]
        side = np.where(rng.random(m) < 0.5, -1.0, 1.0)
        dist = rad + HARD_SIDE_GAP + rng.uniform(0.0, 0.006, m)
        p = course[i] + t[:, None] * seg[i] + side[:, None] * dist[:, None] * normal
        far = rng.random(m) < 0.25
        p[far] = rng.uniform((-hw, -hh), (hw, hh), (int(far.sum()), 2))
        p = np.round(p, 5)
        dc = polyline_distance(p, course)
        ok = (dc >= rad + HARD_SIDE_GAP) & (dc <= HOLE_REACH) & g.contains(p)
        ok[ok] = g.wall_distance(p[ok]) >= rad[ok] + HOLE_LAND
        for j in np.flatnonzero(ok):
            if _free_for_hole(g, course, holes, p[j:j + 1], rad[j:j + 1], ball_radius)[0]:
                holes.append((float(p[j, 0]), float(p[j, 1]), float(rad[j])))
                if len(holes) >= count:
                    break
    return np.array(holes, dtype=float).reshape(-1, 3)
