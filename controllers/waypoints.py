"""Waypoint switching: which point of a plan a low level that stops at points heads for now.

A low level that cannot track a moving reference (``mpc``, ``pid``, ``knn``, ``direction``, an
external policy) is handed the plan's waypoints one by one. :class:`WaypointSwitcher` advances to
the next one when the ball is within ``radius`` of the current one, or earlier when the next one
is already in clear line of sight and the ball is slow (the reference's "changing the waypoint
prematurely", section 4.2.1). The last waypoint is the goal.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class WaypointSwitcher:
    """The current waypoint of a plan and when to move on.

    Args:
        path: ``(K, 2)`` the plan, start first, goal last, metres.
        maze: the layout (line of sight with clearances).
        radius: distance at which a waypoint counts as reached, m.
        early_speed: switch early when the next waypoint is in sight and the ball is slower
            than this, m/s (0: never early).
        clearance: clearance of that sight line from walls, m.
        hole_clearance: its clearance outside holes, m.
        progress: distance gain towards the waypoint that counts as progress, m.
    """

    def __init__(self, path: np.ndarray, maze, radius: float, early_speed: float,
                 clearance: float, hole_clearance: float, progress: float) -> None:
        self.path = np.asarray(path, dtype=np.float64)
        self.maze = maze
        self.radius, self.early_speed = float(radius), float(early_speed)
        self.clearance, self.hole_clearance = float(clearance), float(hole_clearance)
        self.progress = float(progress)
        self.index = 1 if len(self.path) > 1 else 0
        self.best = np.inf

    @property
    def waypoint(self) -> np.ndarray:
        """``(2,)`` the waypoint headed for, m."""
        return self.path[min(self.index, len(self.path) - 1)].copy()

    def advance(self, ball: np.ndarray, speed: Callable[[], float]) -> bool:
        """Moves past every waypoint the ball has reached; returns whether it moved.

        Args:
            ball: ``(2,)`` the ball, m.
            speed: the ball's speed, m/s (called only when an early switch is considered).
        """
        last = len(self.path) - 1
        moved = False
        v = None
        while self.index < last:
            wp = self.path[self.index]
            reached = np.linalg.norm(ball - wp) <= self.radius
            if not reached and self.early_speed > 0:
                if v is None:
                    v = float(speed())
                reached = v < self.early_speed and self.maze.segment_clear(
                    ball, self.path[self.index + 1], self.clearance, self.hole_clearance)
            if not reached:
                break
            self.index += 1
            self.best = np.inf
            moved = True
        return moved

    def closer(self, ball: np.ndarray) -> bool:
        """Whether the ball came closer to the waypoint than ever by ``progress`` (its best
        distance is kept)."""
        d = float(np.linalg.norm(ball - self.waypoint))
        if d < self.best - self.progress:
            self.best = d
            return True
        return False
