"""Procedural layouts: seeded, always connected.

Three kinds, each on a lattice of corridor cells ``width`` cells wide separated by one-cell walls:

- ``backtracker``: a perfect maze (exactly one route between any two places), carved by a
  randomised depth-first search.
- ``braid``: a backtracker maze with dead ends opened into a neighbour, which adds loops.
- ``rooms``: a grid of rooms, each ``room`` lattice cells on a side, joined by doors along a
  random spanning tree plus a few extra doors.

The start is the top-left corridor cell and the goal the bottom-right one, as on a
hand-held labyrinth.
"""

from __future__ import annotations

import numpy as np

from maze.layout import DEFAULT_CELL_SIZE, LayoutError, Maze

KINDS = ("backtracker", "braid", "rooms")
_STEPS = ((-1, 0), (1, 0), (0, -1), (0, 1))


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
) -> Maze:
    """A procedural layout of ``rows x cols`` cells (outer walls included).

    Args:
        kind: ``backtracker``, ``braid`` or ``rooms``.
        rows: grid height in cells, at least ``width + 2``.
        cols: grid width in cells, at least ``width + 2``.
        seed: seed of the generator (ignored when ``rng`` is given).
        width: corridor width in cells.
        loops: ``braid`` only: share of dead ends opened, in [0, 1].
        room: ``rooms`` only: room side in lattice cells.
        cell_size: metres per cell.
        rng: an explicit generator instead of ``seed``.

    Returns:
        A connected Maze with start and goal set.
    """
    if kind not in KINDS:
        raise LayoutError(f"unknown generator {kind!r}; known: {', '.join(KINDS)}")
    if int(width) != width or width < 1:
        raise LayoutError(f"corridor width must be a positive integer of cells, got {width}")
    pitch = width + 1
    n_r, n_c = (rows - 1) // pitch, (cols - 1) // pitch
    if n_r < 1 or n_c < 1:
        raise LayoutError(
            f"a {rows}x{cols} grid is too small for corridors {width} cell(s) wide "
            f"(need at least {pitch + 1}x{pitch + 1})"
        )
    if not 0.0 <= loops <= 1.0:
        raise LayoutError(f"loops must be in [0, 1], got {loops}")
    if int(room) != room or room < 1:
        raise LayoutError(f"room must be a positive integer, got {room}")
    rng = rng if rng is not None else np.random.default_rng(seed)

    if kind == "rooms":
        open_h, open_v = _rooms(n_r, n_c, int(room), rng)
    else:
        open_h, open_v = _backtracker(n_r, n_c, rng)
        if kind == "braid":
            _braid(open_h, open_v, loops, rng)

    walls = np.ones((rows, cols), dtype=bool)
    for r in range(n_r):
        for c in range(n_c):
            r0, c0 = 1 + r * pitch, 1 + c * pitch
            walls[r0 : r0 + width, c0 : c0 + width] = False
            if c + 1 < n_c and open_h[r, c]:  # passage to the right
                walls[r0 : r0 + width, c0 + width] = False
            if r + 1 < n_r and open_v[r, c]:  # passage downwards
                walls[r0 + width, c0 : c0 + width] = False
    if kind == "rooms":
        _clear_room_interiors(walls, n_r, n_c, int(room), width)
    start = (1, 1)
    goal = (1 + (n_r - 1) * pitch + width - 1, 1 + (n_c - 1) * pitch + width - 1)
    name = f"{kind}-{rows}x{cols}-s{seed}" if seed is not None else f"{kind}-{rows}x{cols}"
    return Maze(walls, None, start, goal, cell_size, name, {"generator": kind})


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
    open_h = np.zeros((n_r, n_c), dtype=bool)
    open_v = np.zeros((n_r, n_c), dtype=bool)
    g_r, g_c = -(-n_r // room), -(-n_c // room)  # rooms per column / row (ceil)
    # Inside a room everything is open.
    for r in range(n_r):
        for c in range(n_c):
            if c + 1 < n_c and c // room == (c + 1) // room:
                open_h[r, c] = True
            if r + 1 < n_r and r // room == (r + 1) // room:
                open_v[r, c] = True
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


def _clear_room_interiors(walls: np.ndarray, n_r: int, n_c: int, room: int, width: int) -> None:
    """Remove the pillar cells left inside rooms so each room is one open box."""
    pitch = width + 1
    for r in range(n_r - 1):
        for c in range(n_c - 1):
            same_room = r // room == (r + 1) // room and c // room == (c + 1) // room
            if same_room:
                pr, pc = 1 + r * pitch + width, 1 + c * pitch + width
                walls[pr, pc] = False
