"""Speed profiles: the fastest speed the ball may have at every point of a path.

The low level passes waypoints at speed and stops only at the goal when it follows a profile
(issue "Finish a real board fast"). The model, in the order its limits apply:

- **Acceleration.** On a board tilted by ``theta`` a rolling ball accelerates at most at
  ``a = 5/7 g sin(theta)`` (PHYSICS.md: 0.611 m/s^2 at 5 degrees), speeding up or slowing down
  alike: between two points ``|d(v^2)/ds| <= 2 a`` (:func:`max_accel_for_tilt`).
- **Corners.** At an inner vertex the path turns by ``phi`` (0 straight on, ``pi`` straight back).
  The ball cannot turn on the spot: it rounds the vertex on a circular arc through it whose
  middle is the vertex, swinging out by at most ``room`` metres on the outer side of the turn
  (the inner side is where the obstacle is: a taut path hugs it). An arc of radius ``rho``
  turning by ``phi`` leaves the two segments by ``rho (1 - cos(phi / 2))``, so
  ``rho = room / (1 - cos(phi / 2))``, and the whole acceleration spent sideways gives the
  corner speed ``v_corner = sqrt(a rho)``: sharper turns are slower, a straight vertex is not
  limited, a U-turn stops the ball. ``room`` is a parameter (default 2 mm) or, given the
  C-space, the free room along each corner's outer bisector (at most ``max_room``).
- **Lag.** Optionally, the low level needs ``lag`` seconds to turn the tilt towards a new
  direction; meanwhile the ball runs on straight past the vertex, by ``v lag sin(phi)`` sideways
  (``phi`` capped at a right angle), which must fit in ``room``: ``v_corner <= room / (lag
  sin(phi))``.
- **Top speed** ``max_speed`` everywhere, the start speed at the first point and ``end_speed``
  at the last (0: stop at the goal).

A forward pass (accelerate from the start) and a backward pass (brake into corners and the
goal) give the largest speeds that satisfy all of them at the vertices; between vertices the
speed is ``sqrt(min(v_i^2 + 2 a (s - s_i), v_j^2 + 2 a (s_j - s), max_speed^2))``, the fastest
profile with those vertex speeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from maze.constants import GRAVITY
from maze.numbers import plain

DEFAULT_CORNER_ROOM = 0.002  # m the ball may swing out on the outer side of a corner


def max_accel_for_tilt(tilt: float, rolling: bool = True) -> float:
    """The largest acceleration of the ball on a board tilted by ``tilt`` radians, m/s^2.

    ``5/7 g sin(tilt)`` for a solid ball rolling without slipping (``g sin(tilt)`` sliding).
    """
    if not math.isfinite(tilt) or tilt < 0 or tilt >= math.pi / 2:
        raise ValueError(f"tilt must be an angle in [0, pi/2) radians, got {tilt!r}")
    return (5.0 / 7.0 if rolling else 1.0) * GRAVITY * math.sin(tilt)


@dataclass(frozen=True)
class SpeedProfile:
    """Speeds along a path.

    Attributes:
        path: ``(K, 2)`` the path, metres.
        s: ``(K,)`` arc length at each vertex, metres (0 at the start).
        v: ``(K,)`` the fastest speed at each vertex, m/s.
        limit: ``(K,)`` each vertex's own limit (corner, top, start and end speeds), m/s.
        turn: ``(K,)`` turn angle at each vertex, radians (0 at the ends).
        max_accel: m/s^2.
        max_speed: m/s.
    """

    path: np.ndarray
    s: np.ndarray
    v: np.ndarray
    limit: np.ndarray
    turn: np.ndarray
    max_accel: float
    max_speed: float

    @property
    def length(self) -> float:
        """Path length, metres."""
        return float(self.s[-1])

    def speed_at(self, s) -> np.ndarray:
        """The profile's speed at arc length(s) ``s`` (clipped to the path), m/s."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        a = self.max_accel
        up = self.v[i] ** 2 + 2 * a * (s - self.s[i])
        down = self.v[i + 1] ** 2 + 2 * a * (self.s[i + 1] - s)
        return np.sqrt(np.maximum(np.minimum(np.minimum(up, down), self.max_speed**2), 0.0))

    def sample(self, ds: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
        """``(s, v)`` every ``ds`` metres, vertices included, ``(M,)`` each."""
        s = np.union1d(np.arange(0.0, self.length, ds), self.s)
        return s, self.speed_at(s)

    def point_at(self, s) -> np.ndarray:
        """World point(s) ``(..., 2)`` at arc length(s) ``s``, metres."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        x = np.interp(s, self.s, self.path[:, 0])
        y = np.interp(s, self.s, self.path[:, 1])
        return np.stack([x, y], axis=-1)

    def duration(self, ds: float = 0.0005) -> float:
        """Time to travel the path at the profile's speeds, seconds (trapezoids in ``1/v``)."""
        s, v = self.sample(ds)
        inv = 2.0 / np.maximum(v[1:] + v[:-1], 1e-9)
        return float((np.diff(s) * inv).sum())


def _turns(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Turn angle ``(K,)`` at each vertex and the unit outer bisector ``(K, 2)``."""
    d = np.diff(path, axis=0)
    u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-15)[:, None]
    turn = np.zeros(len(path))
    out = np.zeros((len(path), 2))
    if len(path) > 2:
        a, b = u[:-1], u[1:]
        turn[1:-1] = np.arccos(np.clip((a * b).sum(axis=1), -1.0, 1.0))
        bis = a - b  # points to the outer side of the turn
        out[1:-1] = bis / np.maximum(np.linalg.norm(bis, axis=1), 1e-15)[:, None]
    return turn, out


def _room(cspace, points: np.ndarray, outward: np.ndarray, max_room: float) -> np.ndarray:
    """Free room along each outer bisector: the largest ``t <= max_room`` (within 1/16 of it)
    such that the segment from a point to ``point + t outward`` keeps the clearances."""
    lo = np.zeros(len(points))
    hi = np.full(len(points), max_room)
    for _ in range(5):
        mid = (lo + hi) / 2.0
        ok = cspace.line_of_sight(points, points + mid[:, None] * outward)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    ok = cspace.line_of_sight(points, points + hi[:, None] * outward)
    return np.where(ok, hi, lo)


def speed_profile(path, max_accel: float, max_speed: float, end_speed: float = 0.0,
                  start_speed: float = 0.0, corner_room: float | None = None, cspace=None,
                  max_room: float = 0.01, lag=0.0) -> SpeedProfile:
    """The fastest speed the ball may have along ``path`` (module docstring: the model).

    Args:
        path: ``(K, 2)`` world points, metres, start first (K >= 2).
        max_accel: the ball's largest acceleration, m/s^2 (:func:`max_accel_for_tilt`).
        max_speed: top speed, m/s.
        end_speed: speed at the last point, m/s (0: stop at the goal).
        start_speed: speed at the first point, m/s.
        corner_room: metres the ball may swing out at every corner; None for
            :data:`DEFAULT_CORNER_ROOM`, or, with ``cspace``, the room measured at each corner.
        cspace: a :class:`planners.CSpace` to measure each corner's room in (exact engine).
        max_room: the most room counted at a corner when measuring, metres.
        lag: seconds the low level needs to turn the board's tilt towards a new direction
            (actuator and controller lag), one number or ``(K,)`` per vertex: meanwhile the
            ball runs on straight, so a corner turning by ``phi`` is also taken no faster than
            ``room / (lag sin(min(phi, pi/2)))`` (0: no lag).

    Returns:
        A :class:`SpeedProfile`.

    Raises:
        ValueError: a path that is not ``(K >= 2, 2)`` finite, or a speed or acceleration that
            is negative or not finite (naming it).
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2 or not np.isfinite(path).all():
        raise ValueError(f"path must be a (K >= 2, 2) array of finite metres, got shape "
                         f"{path.shape}")
    for what, v in (("max_accel", max_accel), ("max_speed", max_speed), ("end_speed", end_speed),
                    ("start_speed", start_speed), ("corner_room", corner_room),
                    ("max_room", max_room)):
        if what == "corner_room" and v is None:
            continue
        if isinstance(v, bool) or not (isinstance(v, int | float | np.integer | np.floating)
                                       and math.isfinite(v) and v >= 0):
            raise ValueError(f"{what} must be a non-negative finite number, got {plain(v)}")
    keep = np.r_[True, np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-12]
    sel = np.flatnonzero(keep) if keep.sum() >= 2 else np.array([0, len(path) - 1])
    lag = np.asarray(lag, dtype=float)
    if lag.ndim == 1 and len(lag) == len(path):
        lag = lag[sel]
    path = path[sel]
    a, vmax = float(max_accel), float(max_speed)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    turn, outward = _turns(path)
    if corner_room is not None:
        room = np.full(len(path), float(corner_room))
    elif cspace is not None:
        room = np.full(len(path), DEFAULT_CORNER_ROOM)
        if len(path) > 2:
            room[1:-1] = _room(cspace, path[1:-1], outward[1:-1], float(max_room))
    else:
        room = np.full(len(path), DEFAULT_CORNER_ROOM)
    bend = 1.0 - np.cos(turn / 2.0)
    with np.errstate(divide="ignore"):
        rho = np.where(bend > 1e-12, room / np.maximum(bend, 1e-300), np.inf)
    limit = np.minimum(np.sqrt(a * rho), vmax)
    if lag.ndim == 0:
        lag = np.full(turn.shape, float(lag))
    if lag.shape != turn.shape or not np.isfinite(lag).all() or (lag < 0).any():
        raise ValueError(f"lag must be seconds >= 0, one number or one per vertex, got shape "
                         f"{lag.shape}")
    side = np.sin(np.minimum(turn, np.pi / 2))
    slow = (lag > 0) & (side > 1e-9)
    limit[slow] = np.minimum(limit[slow], room[slow] / (lag[slow] * side[slow]))
    limit[0] = min(float(start_speed), vmax)
    limit[-1] = min(float(end_speed), vmax)
    v = limit.copy()
    ds = np.diff(s)
    for i in range(1, len(v)):  # forward: accelerate from the start
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * a * ds[i - 1]))
    for i in range(len(v) - 2, -1, -1):  # backward: brake into corners and the goal
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a * ds[i]))
    return SpeedProfile(path, s, v, limit, turn, a, vmax)
