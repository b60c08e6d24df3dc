"""The moving reference: where the ball should be, and how fast, over the next control steps.

:class:`Reference` is what a tracking low level (``cmpc``, ``ddpg``) is handed each step;
:func:`straight_reference` makes one towards a plain target; :class:`PathReference` samples one
along a plan and its speed profile.

A plan is a polyline from the ball to the goal; its speed profile (:func:`planners.speed_profile`)
gives the fastest speed the ball may have at each arc length. Each control step the ball is
projected onto the path (its *progress*, which only moves forward, by at most what the ball
could have travelled), and the reference over the next ``H`` steps advances from there at the
profile's speed: ``s_{k+1} = s_k + v(s_k) dt``, with position ``path(s_k)`` and velocity
``v(s_k) t(s_k)`` (``t`` the unit tangent). Near the goal the speed is capped by a creep speed, so
the ball enters the goal's tolerance disc slowly instead of braking through it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Reference:
    """Where the ball should be, and how fast, at the next ``H`` control steps.

    Attributes:
        pos: ``(H, 2)`` positions at ``t + dt, ..., t + H dt``, metres.
        vel: ``(H, 2)`` velocities there, m/s.
    """

    pos: np.ndarray
    vel: np.ndarray

    def __post_init__(self) -> None:
        pos = np.asarray(self.pos, dtype=np.float64).reshape(-1, 2)
        vel = np.asarray(self.vel, dtype=np.float64).reshape(-1, 2)
        if pos.shape != vel.shape or len(pos) == 0:
            raise ValueError(f"reference pos and vel must both be (H, 2), got {pos.shape} and "
                             f"{vel.shape}")
        if not (np.isfinite(pos).all() and np.isfinite(vel).all()):
            raise ValueError("reference holds NaN or inf")
        object.__setattr__(self, "pos", pos)
        object.__setattr__(self, "vel", vel)

    def padded(self, h: int) -> Reference:
        """The first ``h`` steps; a shorter one is extended by holding its last point."""
        if len(self.pos) >= h:
            return Reference(self.pos[:h], self.vel[:h])
        extra = h - len(self.pos)
        pos = np.vstack([self.pos, np.repeat(self.pos[-1:], extra, axis=0)])
        vel = np.vstack([self.vel, np.zeros((extra, 2))])
        return Reference(pos, vel)


CREEP_SPEED = 0.012  # m/s: the speed cap near the goal, so the ball arrives slowly
CREEP_DISTANCE = 0.015  # m before the goal where the cap applies (beyond a 1 cm tolerance)


def arrival_cap(to_go, max_accel: float, creep_speed: float = CREEP_SPEED,
                creep_distance: float = CREEP_DISTANCE):
    """The fastest speed (m/s) that still arrives slowly, ``to_go`` metres before the goal:
    ``min(sqrt(2 a to_go), sqrt(v_c^2 + 2 a max(to_go - d_c, 0)))`` -- braking at ``a`` to the
    creep speed ``v_c`` by ``d_c`` before the goal, and to rest at the goal."""
    to_go = np.maximum(np.asarray(to_go, dtype=np.float64), 0.0)
    brake = np.sqrt(2.0 * max_accel * to_go)
    creep = np.sqrt(creep_speed**2 + 2.0 * max_accel * np.maximum(to_go - creep_distance, 0.0))
    return np.minimum(brake, creep)


def straight_reference(start, goal, speed0: float, max_speed: float, max_accel: float,
                       dt: float, h: int, creep_speed: float = CREEP_SPEED,
                       creep_distance: float = CREEP_DISTANCE) -> Reference:
    """A reference along the straight line ``start -> goal`` that brakes to rest at the goal,
    ``h`` steps of ``dt``: from ``speed0`` it accelerates at ``a`` up to ``max_speed``, and is never
    faster than :func:`arrival_cap` allows (braking to ``creep_speed`` by ``creep_distance``
    before the goal, then to rest at it).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    d = goal - start
    length = float(np.hypot(*d))
    if length < 1e-9:
        return Reference(np.repeat(goal[None], h, axis=0), np.zeros((h, 2)))
    u = d / length

    def cap(s: float) -> float:
        return min(max_speed, float(arrival_cap(length - s, max_accel, creep_speed,
                                                creep_distance)))

    s, v = 0.0, float(speed0)
    pos, vel = np.zeros((h, 2)), np.zeros((h, 2))
    for k in range(h):
        v = min(v + max_accel * dt, cap(s))
        s = min(s + v * dt, length)
        v = min(v, cap(s))  # the speed at the new point, never above what still stops in time
        pos[k], vel[k] = start + s * u, v * u
    return Reference(pos, vel)




class PathReference:
    """A path with its speed profile, sampled as a moving reference.

    Args:
        path: ``(K, 2)`` world points, start first, goal last (K >= 2), metres.
        speed_at: arc length (m) -> the profile's speed there (m/s), vectorised.
        dt: control period, s.
        creep_speed: the speed cap within ``creep_distance`` of the goal, m/s.
        creep_distance: metres before the goal where the creep cap applies.
        cap: optional ``(s, v)`` arrays: a further speed cap against arc length (e.g. slow
            through narrow passages), already braked into (see :func:`braked_cap`).
    """

    def __init__(self, path, speed_at: Callable[[np.ndarray], np.ndarray], dt: float,
                 creep_speed: float = CREEP_SPEED, creep_distance: float = CREEP_DISTANCE,
                 cap: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        keep = np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 1e-9]
        p = p[keep]
        if len(p) < 2:
            p = np.vstack([p, p])
        self.path = p
        seg = np.diff(p, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.tangent = seg / np.maximum(self.seg_len, 1e-12)[:, None]
        self.s = np.r_[0.0, np.cumsum(self.seg_len)]
        self.length = float(self.s[-1])
        self.speed_at = speed_at
        self.dt = float(dt)
        self.creep_speed, self.creep_distance = float(creep_speed), float(creep_distance)
        self.cap = None if cap is None else (np.asarray(cap[0], float), np.asarray(cap[1], float))
        self.progress = 0.0

    def point(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``(..., 2)`` and unit tangents at arc length(s) ``s``."""
        s = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.seg_len) - 1)
        t = self.tangent[i]
        return self.path[i] + (s - self.s[i])[..., None] * t, t

    def speed(self, s) -> np.ndarray:
        """The reference speed at arc length(s) ``s``: the profile, capped near the goal; away
        from the goal never below the creep speed (a corner with no room, where the profile
        would stop the ball, is crept round instead of stalling the plan)."""
        s = np.asarray(s, dtype=np.float64)
        v = np.asarray(self.speed_at(np.clip(s, 0.0, self.length)), dtype=np.float64)
        if self.cap is not None:
            v = np.minimum(v, np.interp(s, self.cap[0], self.cap[1]))
        near_goal = self.length - s < self.creep_distance
        v = np.where(near_goal, np.minimum(v, self.creep_speed), np.maximum(v, self.creep_speed))
        return np.where(s >= self.length, 0.0, np.maximum(v, 0.0))

    def project(self, xy, max_advance: float) -> float:
        """Update and return the progress: the arc length of the path point nearest to ``xy``
        among those at most ``max_advance`` metres ahead of the last progress (never back)."""
        xy = np.asarray(xy, dtype=np.float64)
        lo, hi = self.progress, min(self.progress + max_advance, self.length)
        a = self.path[:-1]
        t = np.clip(((xy - a) * self.tangent).sum(axis=1), 0.0, self.seg_len)
        s_cand = np.clip(self.s[:-1] + t, lo, hi)
        pts, _ = self.point(s_cand)
        d = np.hypot(*(pts - xy).T)
        self.progress = float(s_cand[int(np.argmin(d))])
        return self.progress

    def distance(self, xy) -> float:
        """Distance from ``xy`` to the path point at the current progress, m."""
        p, _ = self.point(self.progress)
        return float(np.hypot(*(np.asarray(xy, float) - p)))

    def reference(self, h: int, speed_now: float | None = None) -> Reference:
        """The next ``h`` steps from the current progress.

        Each step the speed rises by at most one step of the profile's acceleration and is
        capped by the profile where the step lands (so a profile that starts at rest, ``v(0) =
        0``, still gets the ball going).

        Args:
            h: steps.
            speed_now: the ball's speed, where the reference starts (None: the profile's
                speed at the progress).
        """
        s = self.progress
        a_dt = self._accel_step()
        v = float(self.speed(s)) if speed_now is None else float(speed_now)
        pos, vel = np.zeros((h, 2)), np.zeros((h, 2))
        for k in range(h):
            v = min(v + a_dt, float(self.speed(min(s + (v + a_dt) * self.dt, self.length))))
            s = min(s + v * self.dt, self.length)
            p, t = self.point(s)
            pos[k] = p
            vel[k] = t * (v if s < self.length else 0.0)
        return Reference(pos, vel)

    def _accel_step(self) -> float:
        """Speed one step of the profile's steepest rise adds (from the profile itself)."""
        if not hasattr(self, "_dv"):
            s = np.linspace(0.0, self.length, max(int(self.length / 0.002), 2))
            v = np.asarray(self.speed_at(s), dtype=np.float64)
            dv2 = np.diff(v**2) / np.maximum(np.diff(s), 1e-12)
            a = max(float(dv2.max(initial=0.0)) / 2.0, 0.05)
            self._dv = a * self.dt
        return self._dv

    @property
    def done(self) -> bool:
        """Whether the progress has reached the goal."""
        return self.progress >= self.length - 1e-9


def braked_cap(s: np.ndarray, cap: np.ndarray, max_accel: float) -> np.ndarray:
    """A speed cap against arc length ``(M,)`` lowered so that the ball can brake into it:
    ``v(s) = min over s' >= s of sqrt(cap(s')^2 + 2 a (s' - s))`` (a backward pass)."""
    v = np.asarray(cap, dtype=np.float64).copy()
    ds = np.diff(np.asarray(s, dtype=np.float64))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2.0 * max_accel * ds[i]))
    return v


def narrow_cap(path: np.ndarray, maze, ball_radius: float, narrow_room: float,
               narrow_speed: float, max_accel: float, step: float = 0.002
               ) -> tuple[np.ndarray, np.ndarray] | None:
    """``(s, v)``: a speed cap every ``step`` metres of a plan, ``narrow_speed`` where the ball
    has less than ``narrow_room`` to spare (beyond its radius from walls, outside holes; exact
    distances), braked into at ``max_accel``; None where the plan never gets that narrow."""
    seg = np.hypot(*np.diff(path, axis=0).T)
    total = float(seg.sum())
    if total <= 0:
        return None
    s = np.linspace(0.0, total, max(int(total / step), 2))
    cum = np.r_[0.0, np.cumsum(seg)]
    pts = np.stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])], axis=1)
    g = maze.geometry
    room = np.minimum(g.wall_distance(pts) - ball_radius, g.hole_distance(pts))
    cap = np.where(room < narrow_room, narrow_speed, np.inf)
    if not np.isfinite(cap).any():
        return None
    return s, braked_cap(s, np.minimum(cap, 1e3), max_accel)


class PlanTracker:
    """A plan followed with a speed profile: where the ball is along it, and the moving
    reference a tracking low level is handed.

    The profile (:func:`planners.speed_profile`) gives the ball's acceleration on the tilted
    board, the turn at each corner given the low level's ``lag`` and rest at the goal; through
    passages that leave less than ``narrow_room`` the speed is capped at ``narrow_speed``.

    Args:
        path: ``(K, 2)`` the plan, metres.
        maze: the layout.
        dt: control period, s.
        max_accel: the profile's acceleration, m/s^2.
        max_speed: its top speed, m/s.
        start_speed: the ball's speed now, m/s.
        ball_radius: m.
        narrow_room: m, see above.
        narrow_speed: m/s, see above.
        progress: arc length gained that counts as progress, m.
        cspace: the planner's C-space (corner room of the profile), or None.
        lag: seconds (or per point) the low level needs to swing its tilt.
    """

    def __init__(self, path: np.ndarray, maze, dt: float, max_accel: float, max_speed: float,
                 start_speed: float, ball_radius: float, narrow_room: float,
                 narrow_speed: float, progress: float, cspace=None, lag=0.1) -> None:
        import planners

        self.path = np.asarray(path, dtype=np.float64)
        self.dt = float(dt)
        self.progress_step = float(progress)
        self.profile = planners.speed_profile(
            self.path, max_accel, max_speed, end_speed=0.0,
            start_speed=min(start_speed, max_speed), cspace=cspace, lag=lag)
        self.ref = PathReference(self.path, self.profile.speed_at, self.dt,
                                 cap=narrow_cap(self.path, maze, ball_radius, narrow_room,
                                                narrow_speed, max_accel))
        self.best_s = -np.inf

    def project(self, ball: np.ndarray, speed: float) -> tuple[int, bool]:
        """Moves the progress along the plan (at most a few steps of travel ahead).

        Returns:
            The index of the first plan vertex ahead of the progress, and whether the progress
            gained at least ``progress`` metres on its best (or reached the goal).
        """
        ref = self.ref
        ref.project(ball, max_advance=4 * speed * self.dt + 0.002)
        index = min(int(np.searchsorted(ref.s, ref.progress, side="right")), len(self.path) - 1)
        if ref.progress > self.best_s + self.progress_step or ref.done:
            self.best_s = ref.progress
            return index, True
        return index, False

    def nearest(self) -> np.ndarray:
        """``(2,)`` the plan point at the current progress, m."""
        return self.ref.point(self.ref.progress)[0]

    def distance(self, ball: np.ndarray) -> float:
        """Distance from the ball to the plan point at the current progress, m."""
        return self.ref.distance(ball)

    def reference(self, h: int, speed_now: float) -> Reference:
        """The next ``h`` steps of position and velocity along the plan."""
        return self.ref.reference(h, speed_now=speed_now)

    @property
    def done(self) -> bool:
        return self.ref.done
