"""Stress checks of a board's physics: does a ball ever get into or through a wall?

A bang-bang policy (full tilt, switching sign every 20-50 steps per axis) is the hardest test of
the walls: it throws the ball into them at the highest speeds the actuator allows. An *escape*
is any step at which the ball's centre is inside a wall, off the playing area, or flying higher
than half the wall height; falling into a hole ends an episode normally. How deep the ball's
surface sinks into a wall on impact (contacts resolve with some overlap) is reported apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maze.board import Board
from maze.layout import Maze


def walls_only(m: Maze) -> Maze:
    """The same board with its holes filled: a bang-bang ball then meets the walls for the
    whole episode instead of dropping into the first hole it crosses."""
    g = m.geometry
    return Maze.from_geometry(g.size, g.walls, (), name=f"{m.name} (holes filled)")


@dataclass
class StressResult:
    """What :func:`bang_bang` saw.

    Attributes:
        episodes: episodes run.
        steps: control steps run.
        escapes: episodes in which the ball escaped (see the module docstring).
        holes: episodes that ended in a hole.
        max_speed: highest ball speed seen, m/s.
        max_penetration: deepest the ball's surface went into a wall, m.
        first_escape: ``(episode, step, x, y)`` of the first escape, or None.
    """

    episodes: int = 0
    steps: int = 0
    escapes: int = 0
    holes: int = 0
    max_speed: float = 0.0
    max_penetration: float = 0.0
    first_escape: tuple | None = None


def bang_bang(board: Board, rng: np.random.Generator, episodes: int, steps: int = 300
              ) -> StressResult:
    """Run bang-bang episodes from random starts on ``board`` and count escapes.

    Args:
        board: the board (its own layout and ball).
        rng: the generator for starts and switching times.
        episodes: episodes to run.
        steps: control steps per episode.
    """
    g = board.geometry
    r = board.ball.radius
    out = StressResult()
    region = max(g.regions(r + 2e-4, 1e-3), key=lambda p: p.area)
    starts = g.sample_in(rng, region, r + 2e-4, 1e-3, n=episodes)
    for ep in range(episodes):
        board.reset(starts[ep])
        cmd = rng.choice([-1.0, 1.0], size=2) * board.max_angle
        switch = rng.integers(20, 51, size=2)
        escaped = False
        for k in range(steps):
            for axis in (0, 1):
                if k == switch[axis]:
                    cmd[axis] = -cmd[axis]
                    switch[axis] += rng.integers(20, 51)
            board.set_command(cmd)
            ev = board.step()
            out.steps += 1
            if ev.in_hole:
                out.holes += 1
                break
            xy = board.ball_position()
            clear = float(g.wall_distance(xy))
            out.max_penetration = max(out.max_penetration, r - clear)
            out.max_speed = max(out.max_speed, float(np.linalg.norm(board.ball_velocity())))
            if (ev.fell or clear <= 0.0
                    or board.ball_height() > r + board.wall_height / 2) and not escaped:
                escaped = True
                out.escapes += 1
                if out.first_escape is None:
                    out.first_escape = (ep, k, float(xy[0]), float(xy[1]))
        out.episodes += 1
    return out
