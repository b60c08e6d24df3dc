"""The moving reference along a plan: where the ball should be, and how fast, over a horizon.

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

import numpy as np

from controllers.cmpc import CREEP_DISTANCE, CREEP_SPEED, Reference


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
        corridor: the path's safe corridor (:class:`planners.corridor.Corridor`), handed on
            with each reference together with the region of every step.
        regions_of: arc length along ``path`` (m, ``(H,)``) -> the corridor region there;
            None: the corridor's own (``Corridor.region_at``: the path is the corridor's).
    """

    def __init__(self, path, speed_at: Callable[[np.ndarray], np.ndarray], dt: float,
                 creep_speed: float = CREEP_SPEED, creep_distance: float = CREEP_DISTANCE,
                 cap: tuple[np.ndarray, np.ndarray] | None = None, corridor=None,
                 regions_of: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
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
        self.corridor = corridor
        self.regions_of = regions_of if regions_of is not None else (
            corridor.region_at if corridor is not None else None)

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
        pos, vel, arc = np.zeros((h, 2)), np.zeros((h, 2)), np.zeros(h)
        for k in range(h):
            v = min(v + a_dt, float(self.speed(min(s + (v + a_dt) * self.dt, self.length))))
            s = min(s + v * self.dt, self.length)
            p, t = self.point(s)
            pos[k], arc[k] = p, s
            vel[k] = t * (v if s < self.length else 0.0)
        if self.corridor is None:
            return Reference(pos, vel)
        return Reference(pos, vel, self.corridor, self.regions_of(arc))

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
