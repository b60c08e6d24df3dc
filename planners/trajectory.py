"""Minimum-time trajectories through a safe corridor: the racing line and its speeds.

A taut path hugs every obstacle and turns sharply at each; laying a speed profile on it
afterwards (:func:`planners.speed_profile`) is the slowest safe way round a board. Here the
path itself is chosen inside the plan's corridor (:mod:`planners.corridor`) so that it can be
travelled fast, and keeps away from holes where the corridor has room:

1. **The line** (a sparse QP). The corridor's path is sampled every ``ds`` metres; each sample
   ``x_k`` keeps to the region of its piece (both regions at a piece's end, so that every
   segment of the line lies in one convex free region: the line is exactly free). Cost:
   ``w_curv sum |x_{k-1} - 2 x_k + x_{k+1}|^2 / ds^4`` (its curvature, squared, weighted by the
   speed the ball will have there: a bend costs where the ball is fast), ``w_len sum
   |x_{k+1} - x_k|^2 / ds^2``, and soft margins: every side of a region that faces a hole is
   kept ``hole_margin`` + the low level's measured tracking error at that speed further away
   (quadratic penalty on the shortfall; hard sides stay hard), every side facing a wall
   ``wall_margin`` further. Solved by Clarabel (interior point; chosen by measurement against
   OSQP and CasADi + IPOPT, see docs/control.md).
2. **The speeds** (time-optimal path parametrisation, the forward-backward passes that TOPP-RA,
   Pham & Pham 2018, solves exactly for second-order limits). The tilt limit is a box per axis,
   not a circle (PHYSICS.md): along the line the ball's acceleration ``a = a_t t + v^2 kappa``
   (tangent ``t``, curvature vector ``kappa``) keeps ``|a_x|, |a_y| <= accel``; the fastest speed
   at each sample (where some ``a_t`` fits at all) bounds the passes that accelerate from the
   start speed and brake into the goal. The actuator cannot jump: the tilt (so the acceleration)
   changes at most by ``2 accel`` per ``lag`` seconds (the low level's swing time, from its
   tilt-rate and lift limits), which caps the speed where the acceleration must change fast;
   the passes are repeated with that cap.
3. Steps 1-2 run twice: the second line weighs its curvature by the speeds of the first.

The trajectory is handed to the low level as a path with speeds (a
:class:`controllers.reference.PathReference` follows it) together with the corridor region of
every piece of the line, so that the low level keeps each predicted position in the region the
line is in there.

Anchors: minimum-curvature racing lines as a QP (the race-car practice), time-optimal path
parametrisation (Pham & Pham 2018), convex corridors as in FASTER (Tordesillas et al.) and
graphs of convex sets (Marcucci et al. 2023, here with the sequence of sets fixed by the plan),
and the two layers of Gaber, Bi & D'Andrea (2024): a slow, obstacle-aware layer over a fast
tracking MPC.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from planners.corridor import HOLE, WALL, Corridor

logger = logging.getLogger(__name__)

SOLVERS = ("clarabel", "osqp", "daqp")
MM = 1000.0  # the QP works in millimetres (better scaled than metres)
MIN_STEP = 0.3  # each step of the line advances at least this share of the initial step
MAX_STEP = 2.0  # ... and moves at most this many initial steps on either axis


class TrajectoryError(RuntimeError):
    """A trajectory could not be optimised (the solver failed or hit its iteration limit)."""


@dataclass(frozen=True)
class Limits:
    """What the board lets the ball do.

    Attributes:
        accel: the largest acceleration per axis, m/s^2 (the tilt limit is a box per axis).
        max_speed: top speed, m/s.
        jerk: the fastest change of the acceleration per axis, m/s^3 (the tilt's rate limit
            times the acceleration per radian of tilt): one number, or a callable of board
            points ``(N, 2)`` -> ``(N,)`` (the board's lift limit lowers the rate away from the
            axes); ``inf`` for no such limit.
        end_speed: speed at the goal, m/s.
    """

    accel: float
    max_speed: float = 0.5
    jerk: float | Callable = math.inf
    end_speed: float = 0.0

    def __post_init__(self) -> None:
        for what in ("accel", "max_speed", "end_speed"):
            v = getattr(self, what)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"Limits.{what} must be a non-negative number, got {v!r}")
        if self.accel <= 0 or self.max_speed <= 0:
            raise ValueError("Limits.accel and Limits.max_speed must be positive")
        if not callable(self.jerk) and not (isinstance(self.jerk, int | float)
                                            and self.jerk > 0):
            raise ValueError(f"Limits.jerk must be a positive number (m/s^3) or a callable, "
                             f"got {self.jerk!r}")

    def jerk_at(self, xy: np.ndarray) -> np.ndarray:
        """``(N,)`` the jerk limit at points ``(N, 2)``, m/s^3."""
        if callable(self.jerk):
            return np.asarray(self.jerk(xy), dtype=float).reshape(len(xy))
        return np.full(len(xy), float(self.jerk))


@dataclass(frozen=True)
class Trajectory:
    """A line through a corridor with the fastest speeds along it.

    Attributes:
        points: ``(N, 2)`` the line, metres, start first.
        s: ``(N,)`` arc length of each point, metres.
        v: ``(N,)`` speed at each point, m/s.
        t: ``(N,)`` time at each point, s (0 at the start).
        regions: ``(N - 1,)`` the corridor region each segment of the line lies in.
        corridor: the corridor.
        stats: solver, CPU seconds of each stage, iterations, margins kept.
        limits: the limits its speeds keep.
    """

    points: np.ndarray
    s: np.ndarray
    v: np.ndarray
    t: np.ndarray
    regions: np.ndarray
    corridor: Corridor
    stats: dict = field(default_factory=dict)
    limits: Limits | None = None

    def point_regions(self, k: int) -> list[int]:
        """The regions point ``k`` keeps to: those of the segments on either side."""
        out = []
        if k > 0:
            out.append(int(self.regions[k - 1]))
        if k < len(self.regions) and int(self.regions[k]) not in out:
            out.append(int(self.regions[k]))
        return out

    def reoptimize(self, xy, speed: float, window: float = 0.3, hole_margin: float = 0.003,
                   wall_margin: float = 0.001, w_margin: float = 20.0,
                   solver: str = "clarabel", max_iter: int = 200) -> Trajectory:
        """The line re-made from the ball's position over the next ``window`` metres and the
        speeds from the ball's speed (the rest of the line is kept).

        The ball's point replaces the line's nearest point; the line's points up to
        ``window`` further are optimised again (same regions, same cost as
        :func:`racing_line`), joined to the old line there, and the speeds of the whole rest
        are recomputed from ``speed``.

        Raises:
            TrajectoryError: the ball is outside the regions there (a full re-plan is
                needed), or the solve failed.
        """
        p = np.asarray(xy, dtype=float).reshape(2)
        d = np.hypot(*(self.points - p).T)
        k0 = int(np.argmin(d))
        if k0 >= len(self.points) - 2:
            raise TrajectoryError("the ball is at the end of the line: nothing to re-optimise")
        js = self.point_regions(k0)
        if not any(self.corridor.regions[j].contains(p, 1e-9) for j in js):
            raise TrajectoryError(f"the ball ({p[0]:.4f}, {p[1]:.4f}) m is outside the corridor "
                                  f"regions of the line there: re-plan")
        k1 = int(min(np.searchsorted(self.s, self.s[k0] + window), len(self.points) - 1))
        k1 = max(k1, k0 + 2)
        init = np.vstack([p, self.points[k0 + 1:k1 + 1]])
        regs = [[j for j in js if self.corridor.regions[j].contains(p, 1e-9)][:1]]
        regs += [self.point_regions(k) for k in range(k0 + 1, k1 + 1)]
        c0 = time.process_time()
        line, info = _line_qp(self.corridor, init, regs, np.ones(len(init) - 2),
                              np.full(len(init), hole_margin), wall_margin, 1.0, 0.001,
                              w_margin, solver, max_iter)
        line = _inside(self.corridor, line, regs)
        pts = np.vstack([line, self.points[k1 + 1:]])
        regions = np.r_[self.regions[k0:k1], self.regions[k1:]]
        limits = self.limits or Limits(accel=1.0)
        s, v, t = speeds(pts, limits, speed)
        stats = {**info, "cpu_s": time.process_time() - c0, "reoptimized": True}
        return Trajectory(pts, s, v, t, regions.astype(np.int64), self.corridor, stats, limits)

    @property
    def length(self) -> float:
        """Length of the line, metres."""
        return float(self.s[-1])

    @property
    def duration(self) -> float:
        """Time along the line at its speeds, s."""
        return float(self.t[-1])

    def speed_at(self, s) -> np.ndarray:
        """Speed(s) at arc length(s) ``s`` (linear in between), m/s."""
        return np.interp(np.asarray(s, dtype=float), self.s, self.v)

    def region_at(self, s) -> np.ndarray:
        """The corridor region of the segment holding arc length(s) ``s``."""
        i = np.searchsorted(self.s, np.asarray(s, dtype=float), side="right") - 1
        return self.regions[np.clip(i, 0, len(self.regions) - 1)]

    def accelerations(self) -> np.ndarray:
        """``(N, 2)`` the ball's acceleration along the line at its speeds, m/s^2."""
        tan, kap = _frame(self.points)
        a_t = _tangential(self.s, self.v)
        return a_t[:, None] * tan + (self.v**2)[:, None] * kap


# ---------------------------------------------------------------------- geometry
def _frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangents ``(N, 2)`` and curvature vectors ``(N, 2)`` (1/m) of a polyline."""
    d = np.diff(points, axis=0)
    seg = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
    u = d / seg[:, None]
    tan = np.vstack([u[:1], u[:-1] + u[1:], u[-1:]])
    norm = np.hypot(tan[:, 0], tan[:, 1])
    back = norm < 1e-6  # the line doubles back: take the outgoing direction
    tan[back] = np.vstack([u, u[-1:]])[back]
    tan /= np.maximum(np.hypot(tan[:, 0], tan[:, 1]), 1e-12)[:, None]
    kap = np.zeros_like(points)
    if len(points) > 2:
        kap[1:-1] = (u[1:] - u[:-1]) / (0.5 * (seg[1:] + seg[:-1]))[:, None]
    return tan, kap


def _tangential(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``(N,)`` tangential acceleration ``d(v^2)/(2 ds)`` (central where possible), m/s^2."""
    dv2 = np.diff(v**2) / np.maximum(np.diff(s), 1e-12) / 2.0
    a = np.zeros_like(v)
    a[0], a[-1] = dv2[0], dv2[-1]
    a[1:-1] = 0.5 * (dv2[1:] + dv2[:-1])
    return a


def _tangential_range(tan: np.ndarray, kap: np.ndarray, x: np.ndarray, accel: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The tangential accelerations ``[lo, hi]`` that keep ``|a_t t_i + x kappa_i| <= accel``
    on both axes at squared speeds ``x`` (``lo > hi``: none does)."""
    lo = np.full(len(x), -np.inf)
    hi = np.full(len(x), np.inf)
    for i in (0, 1):
        ti, ki = tan[:, i], kap[:, i]
        a_lo, a_hi = -accel - x * ki, accel - x * ki
        big = np.abs(ti) > 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            l1 = np.where(ti > 0, a_lo / ti, a_hi / ti)
            h1 = np.where(ti > 0, a_hi / ti, a_lo / ti)
        lo = np.where(big, np.maximum(lo, l1), lo)
        hi = np.where(big, np.minimum(hi, h1), hi)
        bad = ~big & (np.abs(x * ki) > accel)
        lo = np.where(bad, np.inf, lo)
        hi = np.where(bad, -np.inf, hi)
    return lo, hi


def speeds(points: np.ndarray, limits: Limits, start_speed: float = 0.0,
           jerk_passes: int = 4, cap: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fastest speeds along a polyline under per-axis acceleration and lag limits.

    Args:
        points: ``(N, 2)`` the line, metres (N >= 2).
        limits: the board's limits.
        start_speed: speed at the first point, m/s.
        jerk_passes: repetitions of the lag cap (0: acceleration limits only).
        cap: ``(N,)`` a further speed cap at each point, m/s (braked into), or None.

    Returns:
        ``(s, v, t)``: arc length (m), speed (m/s) and time (s) at each point, ``(N,)`` each.
    """
    pts = np.asarray(points, dtype=float)
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]
    tan, kap = _frame(pts)
    a = float(limits.accel)
    # the fastest squared speed at each point where some tangential acceleration still fits
    lo_x, hi_x = np.zeros(len(pts)), np.full(len(pts), limits.max_speed**2)
    for _ in range(40):
        mid = 0.5 * (lo_x + hi_x)
        lo_a, hi_a = _tangential_range(tan, kap, mid, a)
        ok = lo_a <= hi_a
        lo_x, hi_x = np.where(ok, mid, lo_x), np.where(ok, hi_x, mid)
    mvc = lo_x
    if cap is not None:
        mvc = np.minimum(mvc, np.asarray(cap, dtype=float) ** 2)
    mvc[0] = min(mvc[0], float(start_speed) ** 2)
    mvc[-1] = min(mvc[-1], limits.end_speed**2)
    jerk = limits.jerk_at(pts)
    cap = mvc.copy()
    x = cap
    for _ in range(max(int(jerk_passes), 0) + 1):
        x = _passes(s, tan, kap, cap, a)
        if not np.isfinite(jerk).any():
            break
        v = np.sqrt(x)
        acc = _tangential(s, v)[:, None] * tan + x[:, None] * kap
        dt = np.diff(s) / np.maximum(0.5 * (v[1:] + v[:-1]), 1e-3)
        rate = np.abs(np.diff(acc, axis=0)).max(axis=1) / dt  # m/s^3 per segment
        j = np.minimum(jerk[1:], jerk[:-1])
        over = rate > j * 1.02
        if not over.any():
            break
        # acceleration changes like v^3 along a fixed line: lower the speed by (J / rate)^(1/3)
        f = np.ones(len(pts))
        scale = (j[over] / rate[over]) ** (2.0 / 3.0)
        idx = np.flatnonzero(over)
        np.minimum.at(f, idx, scale)
        np.minimum.at(f, idx + 1, scale)
        cap = np.minimum(cap, x * f)
    v = np.sqrt(np.maximum(x, 0.0))
    vm = np.maximum(0.5 * (v[1:] + v[:-1]), 1e-4)
    t = np.r_[0.0, np.cumsum(np.diff(s) / vm)]
    return s, v, t


@njit(cache=True)
def _range_at(t0, t1, k0, k1, x, a):
    """:func:`_tangential_range` at one point (compiled)."""
    lo, hi = -np.inf, np.inf
    for ti, ki in ((t0, k0), (t1, k1)):
        a_lo, a_hi = -a - x * ki, a - x * ki
        if abs(ti) > 1e-9:
            if ti > 0:
                lo, hi = max(lo, a_lo / ti), min(hi, a_hi / ti)
            else:
                lo, hi = max(lo, a_hi / ti), min(hi, a_lo / ti)
        elif abs(x * ki) > a:
            return np.inf, -np.inf
    return lo, hi


@njit(cache=True)
def _passes(s, tan, kap, cap, a):
    """Forward (accelerate) and backward (brake) passes under ``cap`` (squared speeds)."""
    x = cap.copy()
    n = len(x)
    for k in range(n - 1):
        _, hi = _range_at(tan[k, 0], tan[k, 1], kap[k, 0], kap[k, 1], x[k], a)
        up = x[k] + 2.0 * (s[k + 1] - s[k]) * max(hi, 0.0)
        x[k + 1] = min(x[k + 1], up)
    for k in range(n - 2, -1, -1):
        lo, _ = _range_at(tan[k + 1, 0], tan[k + 1, 1], kap[k + 1, 0], kap[k + 1, 1], x[k + 1],
                          a)
        down = x[k + 1] + 2.0 * (s[k + 1] - s[k]) * max(-lo, 0.0)
        x[k] = min(x[k], down)
    for k in range(n):
        x[k] = max(x[k], 0.0)
    return x


# ---------------------------------------------------------------------- the line
def _samples(cor: Corridor, ds: float) -> tuple[np.ndarray, list[list[int]], np.ndarray]:
    """Initial points along the corridor's path every ``ds`` metres or less (each piece in
    at least two steps), the regions each point must keep to, and each segment's region."""
    pts, regs, seg_reg = [], [], []
    p = cor.path
    for j, r in enumerate(cor.regions):
        i0, i1 = r.piece
        piece = p[i0:i1 + 1]
        if len(piece) < 2:
            piece = np.vstack([piece, piece])
        ls = np.r_[0.0, np.cumsum(np.hypot(*np.diff(piece, axis=0).T))]
        n = max(int(math.ceil(ls[-1] / ds - 1e-9)), 2)
        t = np.linspace(0.0, ls[-1], n + 1)
        sub = np.stack([np.interp(t, ls, piece[:, 0]), np.interp(t, ls, piece[:, 1])], axis=1)
        if j == 0:
            pts.append(sub[:1])
            regs.append([0])
        else:
            regs[-1].append(j)  # the piece's first point ends the previous piece
        pts.append(sub[1:])
        regs.extend([j] for _ in range(n))
        seg_reg.extend([j] * n)
    return np.vstack(pts), regs, np.asarray(seg_reg, dtype=np.int64)


def _line_qp(cor: Corridor, init: np.ndarray, regs: list[list[int]], weight: np.ndarray,
             margin_hole: np.ndarray, margin_wall: float, w_curv: float, w_len: float,
             w_margin: float, solver: str, max_iter: int, risk: np.ndarray | None = None,
             bend: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Solve the line's QP (module docstring, step 1); returns ``(N, 2)`` points and stats.

    Variables: the points' x (``n``), their y (``n``), then one slack per soft margin row;
    millimetres. A side facing a hole keeps ``margin_hole`` (per point) more room, and, on the
    outer side of a turn (its normal against the curvature ``bend`` of the previous line
    there, ``(n, 2)``), ``risk`` (per point) more again. The spacing ``h`` of the initial
    samples enters the curvature (second differences for uneven spacing) and bounds each step
    of the line: it advances along the initial step's direction by at least ``MIN_STEP h`` and
    moves at most ``MAX_STEP h`` on either axis (no point bunches or doubles back, so the
    curvature stays meaningful).
    """
    import scipy.sparse as sp

    n = len(init)
    d = np.diff(init, axis=0) * MM
    h = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-6)  # mm
    u = d / h[:, None]
    h0, h1 = h[:-1], h[1:]
    # curvature of interior point k: 2 / (h0 + h1) * ((x_{k+1} - x_k) / h1 - (x_k - x_{k-1}) / h0)
    c0, c2 = 2.0 / (h0 * (h0 + h1)), 2.0 / (h1 * (h0 + h1))
    ii = np.repeat(np.arange(n - 2), 3)
    jj = (np.arange(n - 2)[:, None] + np.arange(3)[None, :]).ravel()
    vv = np.stack([c0, -(c0 + c2), c2], axis=1).ravel()
    d2 = sp.csr_matrix((vv, (ii, jj)), shape=(n - 2, n))
    d1 = sp.diags([-1.0, 1.0], [0, 1], shape=(n - 1, n))
    wc = sp.diags(w_curv * weight * 0.5 * (h0 + h1))
    wl = sp.diags(w_len / h)
    P1 = (d2.T @ wc @ d2 + d1.T @ wl @ d1).tocsc()
    rows, cols, vals, ub, lb = [], [], [], [], []
    soft = []
    r = 0
    for k, js in enumerate(regs):
        for j in js:
            reg = cor.regions[j]
            for a, b, kind in zip(reg.A, reg.b, reg.kind, strict=True):
                rows += [r, r]
                cols += [k, n + k]
                vals += [a[0], a[1]]
                ub.append(b * MM)
                lb.append(-np.inf)
                r += 1
                m = margin_hole[k] if kind == HOLE else margin_wall if kind == WALL else 0.0
                if kind == HOLE and risk is not None and bend is not None and \
                        float(a @ bend[k]) < -1e-9:
                    m += risk[k]  # a hole on the outer side of the turn
                if m > 0 and 0 < k < n - 1:
                    soft.append((k, a, (b - m) * MM))
    # the steps: progress along the initial direction, bounded moves
    for k in range(n - 1):
        rows += [r, r, r, r]
        cols += [k, k + 1, n + k, n + k + 1]
        vals += [-u[k, 0], u[k, 0], -u[k, 1], u[k, 1]]
        lb.append(MIN_STEP * h[k])
        ub.append(np.inf)
        r += 1
        for axis in (0, 1):
            rows += [r, r]
            cols += [axis * n + k, axis * n + k + 1]
            vals += [-1.0, 1.0]
            lb.append(-MAX_STEP * h[k])
            ub.append(MAX_STEP * h[k])
            r += 1
    n_s = len(soft)
    for i, (k, a, bound) in enumerate(soft):
        rows += [r, r, r]
        cols += [k, n + k, 2 * n + i]
        vals += [a[0], a[1], -1.0]
        ub.append(bound)
        lb.append(-np.inf)
        r += 1
    # fixed ends, non-negative slacks
    ends = init[[0, -1]] * MM
    eq_rows = list(range(r, r + 4))
    for c, v in zip((0, n - 1, n, 2 * n - 1), (ends[0, 0], ends[1, 0], ends[0, 1], ends[1, 1]),
                    strict=True):
        rows.append(r)
        cols.append(c)
        vals.append(1.0)
        ub.append(v)
        lb.append(v)
        r += 1
    for i in range(n_s):
        rows.append(r)
        cols.append(2 * n + i)
        vals.append(1.0)
        lb.append(0.0)
        ub.append(np.inf)
        r += 1
    nv = 2 * n + n_s
    Acon = sp.csc_matrix((vals, (rows, cols)), shape=(r, nv))
    P = sp.block_diag([P1, P1, sp.identity(n_s) * w_margin], format="csc")
    q = np.zeros(nv)
    upper, lower = np.asarray(ub, dtype=float), np.asarray(lb, dtype=float)
    t0 = time.process_time()
    if solver == "clarabel":
        z, info = _clarabel(P, q, Acon, lower, upper, eq_rows, max_iter)
    elif solver == "osqp":
        z, info = _osqp(P, q, Acon, lower, upper, max_iter)
    elif solver == "daqp":
        z, info = _daqp_dense(P, q, Acon, lower, upper, eq_rows, max_iter)
    else:
        raise ValueError(f"unknown trajectory solver {solver!r}; known: {', '.join(SOLVERS)}")
    info["cpu_s"] = time.process_time() - t0
    info.update(variables=nv, constraints=r, soft_rows=n_s)
    return np.stack([z[:n], z[n:2 * n]], axis=1) / MM, info


def _clarabel(P, q, A, lower, upper, eq_rows, max_iter):
    import clarabel
    import scipy.sparse as sp

    eq = np.zeros(A.shape[0], dtype=bool)
    eq[eq_rows] = True
    up_rows = ~eq & np.isfinite(upper)
    lo_rows = ~eq & np.isfinite(lower)
    M = sp.vstack([A[eq], A[up_rows], -A[lo_rows]], format="csc")
    b = np.r_[upper[eq], upper[up_rows], -lower[lo_rows]]
    cones = [clarabel.ZeroConeT(int(eq.sum())),
             clarabel.NonnegativeConeT(int(up_rows.sum() + lo_rows.sum()))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = int(max_iter)
    settings.time_limit = math.inf  # never a wall-clock limit: the same input, the same line
    solver = clarabel.DefaultSolver(sp.triu(P, format="csc"), q, M, b, cones, settings)
    sol = solver.solve()
    status = str(sol.status)
    if "Solved" not in status:
        raise TrajectoryError(f"the line's QP was not solved by clarabel: {status} after "
                              f"{sol.iterations} iterations")
    return np.asarray(sol.x), {"solver": "clarabel", "status": status,
                               "iterations": int(sol.iterations)}


def _daqp_dense(P, q, A, lower, upper, eq_rows, max_iter):
    """The same QP through DAQP (dense: it is the controller's solver; here for comparison)."""
    import daqp

    Ad = A.toarray()
    up = np.where(np.isfinite(upper), upper, 1e30)
    lo = np.where(np.isfinite(lower), lower, -1e30)
    sense = np.zeros(len(up), dtype=np.intc)
    sense[eq_rows] = 5
    x, _, flag, info = daqp.solve(P.toarray(), q, Ad, up, lo, sense,
                                  iter_limit=int(max_iter) * 100)
    if flag < 1:
        raise TrajectoryError(f"the line's QP was not solved by daqp: exit flag {flag} after "
                              f"{info.get('iterations')} iterations")
    return np.asarray(x), {"solver": "daqp", "status": str(flag),
                           "iterations": int(info.get("iterations", 0))}


def _osqp(P, q, A, lower, upper, max_iter):
    import osqp
    import scipy.sparse as sp

    m = osqp.OSQP()
    m.setup(sp.triu(P, format="csc"), q, A, lower, upper, verbose=False, max_iter=int(max_iter),
            eps_abs=1e-5, eps_rel=1e-5, polishing=True, time_limit=1e10)
    res = m.solve()
    status = str(res.info.status)
    if "solved" not in status.lower() or "inaccurate" in status.lower():
        raise TrajectoryError(f"the line's QP was not solved by osqp: {status} after "
                              f"{res.info.iter} iterations")
    return np.asarray(res.x), {"solver": "osqp", "status": status,
                               "iterations": int(res.info.iter)}


def racing_line(corridor: Corridor, limits: Limits, start_speed: float = 0.0,
                ds: float = 0.004, hole_margin: float = 0.003, wall_margin: float = 0.001,
                tracking_error: Callable | None = None, w_curv: float = 1.0,
                w_len: float = 0.05, w_margin: float = 20.0, rounds: int = 2,
                solver: str = "clarabel", max_iter: int = 200,
                weighting: Callable | None = None) -> Trajectory:
    """The minimum-time line through ``corridor`` and its speeds (module docstring).

    Args:
        corridor: the plan's corridor (:func:`planners.corridor.build_corridor`).
        limits: the board's limits (per-axis acceleration, top speed, lag).
        start_speed: the ball's speed at the start, m/s.
        ds: spacing of the line's points, metres.
        hole_margin: room the line keeps beyond the corridor's sides that face holes, where
            the corridor has it (soft), metres.
        wall_margin: the same for sides facing walls, metres.
        tracking_error: speed (m/s, ``(N,)``) -> how far the low level strays from its
            reference at that speed (p99, metres, ``(N,)``); added to ``hole_margin`` where a
            hole is on the outer side of a turn (the speeds of the previous round), and, where
            the corridor leaves less room to a hole than that, the speed is capped to the one
            whose error fits (:func:`hole_room`).
        w_curv: weight of the squared curvature.
        w_len: weight of the squared segment lengths (keeps the points evenly spread).
        w_margin: weight of a margin's squared shortfall, per mm^2.
        rounds: line-then-speeds rounds (the second weighs the curvature by the speeds).
        solver: ``"clarabel"``, ``"osqp"`` or ``"daqp"`` (the measured comparison is in
            docs/control.md).
        max_iter: the solver's iteration limit (never a time limit).

    Returns:
        A :class:`Trajectory`.

    Raises:
        TrajectoryError: the solver failed or stopped at its iteration limit (naming it).
        ValueError: an unknown solver or a bad parameter (naming it).
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown trajectory solver {solver!r}; known: {', '.join(SOLVERS)}")
    for what, v in (("ds", ds), ("hole_margin", hole_margin), ("wall_margin", wall_margin),
                    ("w_curv", w_curv), ("w_len", w_len), ("w_margin", w_margin)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
            raise ValueError(f"racing_line: {what} must be a non-negative number, got {v!r}")
    if ds <= 0:
        raise ValueError(f"racing_line: ds must be positive, got {ds!r}")
    c0 = time.process_time()
    init, regs, seg_reg = _samples(corridor, ds)
    n = len(init)
    if n < 3:
        s, v, t = speeds(init, limits, start_speed)
        return Trajectory(init, s, v, t, seg_reg, corridor, {"solver": "none"})
    pts = init
    _, v, _ = speeds(init, limits, start_speed, jerk_passes=0)
    infos = []
    for _ in range(max(int(rounds), 1)):
        weight = np.ones(n - 2) if weighting is None else weighting(v)[1:-1]
        risk = np.zeros(n) if tracking_error is None else np.asarray(
            tracking_error(v), dtype=float).reshape(n)
        _, bend = _frame(_smooth(pts))
        line, info = _line_qp(corridor, init, regs, weight, np.full(n, float(hole_margin)),
                              float(wall_margin), w_curv, w_len, w_margin, solver, max_iter,
                              risk=risk, bend=bend)
        infos.append(info)
        pts = _inside(corridor, line, regs)
        room_cap = None if tracking_error is None else _room_cap(
            corridor, pts, seg_reg, tracking_error, limits.max_speed)
        s, v, t = speeds(pts, limits, start_speed, cap=room_cap)
    stats = {"solver": solver, "qp_cpu_s": sum(i["cpu_s"] for i in infos),
             "iterations": [i["iterations"] for i in infos], "points": n,
             "variables": infos[-1]["variables"], "constraints": infos[-1]["constraints"],
             "cpu_s": time.process_time() - c0}
    return Trajectory(pts, s, v, t, seg_reg, corridor, stats, limits)


def hole_room(cor: Corridor, pts: np.ndarray, seg_reg: np.ndarray) -> np.ndarray:
    """``(N,)`` how far each point of a line may stray before it comes over a hole, metres: its
    distance to the nearest side of its regions that faces a hole, plus the corridor's hole
    clearance (``inf`` where no side faces one)."""
    n = len(pts)
    room = np.full(n, np.inf)
    for k in range(n):
        for j in {int(seg_reg[max(k - 1, 0)]), int(seg_reg[min(k, len(seg_reg) - 1)])}:
            r = cor.regions[j]
            sel = r.kind == HOLE
            if sel.any():
                room[k] = min(room[k], float((r.b[sel] - r.A[sel] @ pts[k]).min()))
    return room + cor.hole_clearance


def band_width(traj: Trajectory) -> np.ndarray:
    """``(N,)`` how wide the corridor is across the line at each of its points, metres: the
    chord of the point's regions normal to the line there (the wider of a piece end's two).
    A passage barely wider than the ball is narrow here; a line that passes close to a wall by
    choice (at a turn's apex) is not."""
    tan, _ = _frame(traj.points)
    nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    out = np.zeros(len(traj.points))
    for k, p in enumerate(traj.points):
        best = 0.0
        for j in traj.point_regions(k):
            r = traj.corridor.regions[j]
            an = r.A @ nrm[k]
            room = r.b - r.A @ p
            with np.errstate(divide="ignore", invalid="ignore"):
                up = np.min(np.where(an > 1e-12, room / an, np.inf))
                down = np.min(np.where(an < -1e-12, room / -an, np.inf))
            best = max(best, float(up + down))
        out[k] = best
    return out


def _room_cap(cor: Corridor, pts: np.ndarray, seg_reg: np.ndarray, tracking_error: Callable,
              max_speed: float, floor: float = 0.02) -> np.ndarray:
    """``(N,)`` the fastest speed at each point whose tracking error (p99) still fits the room
    to the nearest hole there (:func:`hole_room`); ``floor`` m/s where even the slowest does
    not."""
    grid = np.linspace(floor, max_speed, 64)
    err = np.asarray(tracking_error(grid), dtype=float)
    room = hole_room(cor, pts, seg_reg)
    ok = err[None, :] <= room[:, None]  # (N, 64)
    # the fastest grid speed below which every speed fits (errors grow with speed)
    last = np.where(ok.all(axis=1), len(grid) - 1, np.argmin(ok, axis=1) - 1)
    return np.where(last >= 0, grid[np.maximum(last, 0)], floor)


def _smooth(pts: np.ndarray, passes: int = 3) -> np.ndarray:
    """A polyline with its inner points averaged with their neighbours (for the direction of
    a turn at a corner of the taut path, not for its size)."""
    out = pts.copy()
    for _ in range(passes):
        out[1:-1] = 0.25 * out[:-2] + 0.5 * out[1:-1] + 0.25 * out[2:]
    return out


def _inside(cor: Corridor, pts: np.ndarray, regs: list[list[int]]) -> np.ndarray:
    """The solver's points moved back inside their regions where an iterate sits a hair
    (up to solver tolerance) outside: projected onto the violated sides."""
    out = pts.copy()
    for k, js in enumerate(regs):
        for _ in range(3):
            worst = 0.0
            for j in js:
                reg = cor.regions[j]
                viol = reg.A @ out[k] - reg.b
                i = int(np.argmax(viol))
                if viol[i] > 0:
                    out[k] -= (viol[i] + 1e-10) * reg.A[i]
                    worst = max(worst, float(viol[i]))
            if worst == 0.0:
                break
    return out


# ---------------------------------------------------------------------- the NLP alternative
def min_time_nlp(traj: Trajectory, limits: Limits, start_speed: float = 0.0, dt: float = 0.05,
                 hole_margin: float = 0.003, w_margin: float = 20.0, max_iter: int = 500
                 ) -> Trajectory:
    """The same problem as one nonlinear program (CasADi + IPOPT), warm-started from ``traj``.

    Direct transcription in time: knots every ``h = T / N`` seconds (``N`` from ``traj``'s
    duration and ``dt``), position and velocity per knot, the acceleration per step as the
    control (a box per axis, its change per step at most ``jerk h``), both ends of each step in
    the corridor region ``traj`` has there, and ``T`` free: minimise ``T`` plus the margins'
    squared shortfall (``w_margin`` per mm^2, as in the line's QP). It drops the two-stage
    split (line, then speeds) for the price of a nonconvex solve; the benchmark in
    docs/control.md compares both.

    Raises:
        ImportError: CasADi is not installed (``pip install casadi``).
        TrajectoryError: IPOPT did not converge within ``max_iter`` iterations.
    """
    try:
        import casadi as ca
    except ImportError as exc:  # pragma: no cover - the optional solver
        raise ImportError("min_time_nlp needs CasADi: pip install casadi") from exc
    cor = traj.corridor
    t0 = time.process_time()
    n = max(int(round(traj.duration / dt)), 4)
    times = np.linspace(0.0, traj.duration, n + 1)
    s_k = np.interp(times, traj.t, traj.s)
    px = np.interp(s_k, traj.s, traj.points[:, 0])
    py = np.interp(s_k, traj.s, traj.points[:, 1])
    # each step's region: the line's region halfway through it
    seg = traj.region_at(0.5 * (s_k[:-1] + s_k[1:]))
    vel = np.gradient(np.stack([px, py], axis=1), times, axis=0)
    opti = ca.Opti()
    P = opti.variable(2, n + 1)
    V = opti.variable(2, n + 1)
    U = opti.variable(2, n)
    T = opti.variable()
    h = T / n
    opti.subject_to(P[:, 1:] == P[:, :-1] + h * V[:, :-1] + 0.5 * h**2 * U)
    opti.subject_to(V[:, 1:] == V[:, :-1] + h * U)
    a = float(limits.accel)
    opti.subject_to(opti.bounded(-a, ca.vec(U), a))
    jerk = float(np.min(limits.jerk_at(traj.points)))
    if np.isfinite(jerk):
        opti.subject_to(opti.bounded(-jerk * h, ca.vec(U[:, 1:] - U[:, :-1]), jerk * h))
    opti.subject_to(opti.bounded(-limits.max_speed, ca.vec(V), limits.max_speed))
    opti.subject_to(P[:, 0] == traj.points[0])
    opti.subject_to(P[:, -1] == traj.points[-1])
    v0 = vel[0] / max(np.hypot(*vel[0]), 1e-9) * float(start_speed)
    opti.subject_to(V[:, 0] == v0)
    opti.subject_to(V[:, -1] == 0)
    opti.subject_to(opti.bounded(0.2 * traj.duration, T, 5.0 * traj.duration))
    cost = T
    slacks = []
    for k in range(n):
        reg = cor.regions[int(seg[k])]
        for c in (k, k + 1):
            opti.subject_to(ca.mtimes(reg.A, P[:, c]) <= reg.b)
        holes = reg.kind == HOLE
        if holes.any() and 0 < k:
            sl = opti.variable(int(holes.sum()))
            opti.subject_to(sl >= 0)
            opti.subject_to(ca.mtimes(reg.A[holes], P[:, k]) <= reg.b[holes] - hole_margin + sl)
            slacks.append(sl)
            cost = cost + w_margin * MM**2 * ca.sumsqr(sl) * 1e-3
    opti.minimize(cost)
    opti.set_initial(P, np.stack([px, py]))
    opti.set_initial(V, vel.T)
    opti.set_initial(U, np.diff(vel, axis=0).T / np.diff(times))
    opti.set_initial(T, traj.duration)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": int(max_iter),
                                                 "sb": "yes", "max_cpu_time": 1e6})
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        raise TrajectoryError(f"the min-time NLP was not solved by IPOPT within {max_iter} "
                              f"iterations: {opti.return_status()}") from exc
    pts = np.asarray(sol.value(P)).T
    vv = np.asarray(sol.value(V)).T
    tt = float(sol.value(T))
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]
    stats = {"solver": "ipopt", "knots": n + 1, "iterations": int(sol.stats()["iter_count"]),
             "cpu_s": time.process_time() - t0}
    return Trajectory(pts, s, np.hypot(vv[:, 0], vv[:, 1]), np.linspace(0.0, tt, n + 1),
                      seg.astype(np.int64), cor, stats)
