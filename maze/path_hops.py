"""Hops drawn along a plan: the low-level skill where a plan follower meets the danger.

A plan on a hard board passes 1-2 mm from a hole's edge and turns just before holes placed
where an overshooting ball goes (:func:`maze.generate.hard_board`). Hops drawn at random angles
rarely go there; hops drawn along the plan always do. :class:`PathHops` holds a plan (``(K, 2)``
world points, metres, e.g. the ``course`` planner's path through the board's course) with its
speed profile and draws, from a point of the plan or from the ball near it, the next goal ahead
along the plan in clear sight, with the plan's direction and a speed under its profile there
(what a plan follower's reference asks of the low level). :class:`maze.env.LabyrinthLocalEnv`
uses it when built with ``hop_path=...``; the training tasks build the plan
(``experiments.training``, ``task.courses``).
"""

from __future__ import annotations

import math

import numpy as np

# How far behind and ahead of the last known place on the plan the ball is looked for (m): a
# course doubles back past its own earlier stretches behind a wall, so the nearest point of the
# whole plan may lie in another corridor.
BEHIND, AHEAD = 0.02, 0.15
CANDIDATES = 24  # goals tried between the shortest and the drawn hop, farthest first


class PathHops:
    """Goals ahead along a plan, in clear sight of the ball.

    Args:
        path: ``(K >= 2, 2)`` world points, metres (a plan: each segment clear at the
            clearances below).
        speed: ``(K,)`` the fastest speed at each point (a speed profile), m/s, or None (no cap
            beyond the env's own).
        geometry: the board's :class:`maze.geometry.Geometry` (sight checks).
        clearance: the ball centre's distance from walls a hop keeps, metres (the plan's).
        hole_clearance: its distance outside holes' edges, metres.
        min_hop: shortest goal distance along the plan worth a hop, metres.

    Raises:
        ValueError: a path that is not ``(K >= 2, 2)`` finite points with some length, or a
            speed of another length, negative or not finite.
    """

    def __init__(self, path, speed, geometry, clearance: float, hole_clearance: float,
                 min_hop: float) -> None:
        p = np.asarray(path, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"hop_path must be (K >= 2, 2) finite points in metres, got shape "
                             f"{p.shape}")
        seg = np.hypot(*np.diff(p, axis=0).T)
        keep = np.concatenate([[True], seg > 1e-9])  # repeated points carry no direction
        p, seg = p[keep], seg[seg > 1e-9]
        if len(p) < 2:
            raise ValueError("hop_path has no length (all its points coincide)")
        self.path = p
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.s[-1])
        if speed is None:
            self.speed = None
        else:
            v = np.asarray(speed, dtype=float).reshape(-1)
            if len(v) != len(keep) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"hop_path_speed must be ({len(keep)},) finite speeds >= 0 "
                                 f"(one per point of hop_path), got {np.asarray(speed).shape}")
            self.speed = v[keep]
        self.geometry = geometry
        self.clearance, self.hole_clearance = float(clearance), float(hole_clearance)
        self.min_hop = float(min_hop)
        self.where = 0.0  # arc length of the ball's last known place on the plan

    def at(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Points ``(N, 2)`` and unit directions ``(N, 2)`` of the plan at arc lengths ``s``."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.path) - 2)
        d = self.path[i + 1] - self.path[i]
        n = np.hypot(*d.T)[:, None]
        t = (s - self.s[i])[:, None] / n
        return self.path[i] + t * d, d / n

    def speed_at(self, s: float) -> float:
        """The profile's speed at arc length ``s`` (inf without a profile), m/s."""
        if self.speed is None:
            return math.inf
        return float(np.interp(s, self.s, self.speed))

    def locate(self, xy) -> float:
        """The arc length of the point of the plan nearest ``xy`` within ``BEHIND`` / ``AHEAD``
        of the last known place (which it becomes)."""
        lo, hi = self.where - BEHIND, self.where + AHEAD
        i = np.flatnonzero((self.s[1:] >= lo) & (self.s[:-1] <= hi))
        if len(i) == 0:
            i = np.arange(len(self.path) - 1)
        a, b = self.path[i], self.path[i + 1]
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", np.asarray(xy) - a, d) / np.einsum("ij,ij->i", d, d),
                    0.0, 1.0)
        gap = np.hypot(*(a + t[:, None] * d - np.asarray(xy)).T)
        k = int(np.argmin(gap))
        self.where = float(self.s[i[k]] + t[k] * (self.s[i[k] + 1] - self.s[i[k]]))
        return self.where

    def start(self, rng: np.random.Generator) -> np.ndarray:
        """A point of the plan where a hop can begin (uniform in arc length, leaving at least
        ``min_hop`` ahead), which becomes the last known place."""
        self.where = float(rng.uniform(0.0, max(self.length - self.min_hop, 0.0)))
        return self.at(self.where)[0][0].copy()

    def goal(self, ball, hop: float) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The farthest point up to ``hop`` metres ahead along the plan of the ball's place on it
        that the ball's centre can roll to in a straight line (walls and holes at the
        clearances), at least ``min_hop`` ahead (or the plan's end when nearer).

        Returns:
            ``(goal (2,), direction (2,), arc length)``, or None when no such point is in sight.
        """
        ball = np.asarray(ball, dtype=float)[:2]
        s0 = self.locate(ball)
        left = self.length - s0
        if left <= 1e-6:
            return None
        near = min(self.min_hop, left)
        far = min(max(float(hop), near), left)
        s = s0 + np.linspace(far, near, CANDIDATES)
        pts, dirs = self.at(s)
        ok = np.asarray(self.geometry.segment_clear(np.broadcast_to(ball, pts.shape), pts,
                                                    self.clearance, self.hole_clearance),
                        dtype=bool)
        if not ok.any():
            return None
        k = int(np.argmax(ok))  # the farthest clear one
        return pts[k].copy(), dirs[k].copy(), float(s[k])
