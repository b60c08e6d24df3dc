"""A constrained model-predictive controller that tracks a moving reference (OSQP).

The plan follower (:mod:`controllers.follow`) asks for a *moving* reference: where the ball should
be and how fast, over the next ``horizon`` control steps, along the plan and its speed profile.
This controller tracks it with a quadratic program solved every step:

- **Model.** Per axis ``x = (p, v, tilt)``, ``x' = A x + B u`` with ``u`` the commanded tilt: the
  linear ball + actuator model identified by least squares from the random-command samples
  (:func:`controllers.mpc.identify`, the same model the LQR ``mpc`` uses). Both axes share it.
- **Cost.** Position and velocity errors against the reference, the command and its change.
- **Constraints.** The command stays within the env's full-scale tilt (hard); it changes by at
  most ``max_tilt_rate * dt`` per step (hard: the actuator's rate limit, shrunk with the ball's
  distance from the axes as the board's lift limit does); the ball keeps its radius from the
  walls and ``hole_margin`` outside the holes near its predicted path (soft). Obstacles enter as
  separating half-planes: for each predicted position, the nearest points of the nearest walls
  (rectangles) and holes (discs) give ``n . p >= n . q + clearance``. These are linear, exact for
  the geometry at the linearisation point, and keep the problem a QP; a slack per step with a
  large penalty keeps it feasible when the ball is already too close (it then pushes away).
- **Solver.** OSQP (sparse ADMM QP solver; warm-started, with a time limit), chosen because the
  problem is a small convex QP with a fixed sparsity pattern: only the linear cost, the bounds and
  the half-plane coefficients change between steps (``OSQP.update``).

If a solve fails (numerical trouble, time limit with an unusable iterate) the controller falls
back to the LQR law of :class:`controllers.mpc.MpcController` towards the reference and counts
the fallback (:attr:`fallbacks`); it never raises in the middle of an episode.

This is the fast tracking layer of a two-layer scheme; the slow obstacle-aware layer is the
planner with its speed profile (:func:`planners.speed_profile`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from controllers.base import Controller, Physics, read_state
from controllers.dynamics import SamplePlan, load_or_collect
from controllers.mpc import AxisModel, identify, lqr_gain

try:  # the solver is an optional extra: pip install -e .[mpc]
    import osqp
except ImportError:  # pragma: no cover - exercised by a test that hides the module
    osqp = None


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


class ConstrainedMpcController(Controller):
    """Tracks a moving reference under tilt, tilt-rate, wall and hole constraints (OSQP).

    Args:
        physics: the board's physics (dt, full-scale tilt, ball radius, actuator limits).
        horizon: prediction steps of ``dt``.
        q_pos: weight of the squared position error, 1/m^2.
        q_vel: weight of the squared velocity error, s^2/m^2.
        r: weight of the squared command, 1/rad^2.
        r_rate: weight of the squared command change per step, 1/rad^2.
        terminal: the last step's error weights are multiplied by this.
        max_tilt: command limit, rad (default: the env's full-scale tilt).
        max_tilt_rate: command rate limit, rad/s (default: the joints' speed limit).
        lift_speed: the board's limit on the plate's speed under the ball, m/s; the rate limit
            shrinks to ``lift_speed / (|x| + |y|)`` away from the axes (None: no such limit).
        wall_margin: the ball centre keeps its radius plus this from walls, m.
        hole_margin: the ball centre keeps this outside holes, m.
        n_obstacles: nearest obstacles (walls and holes) constrained per predicted step.
        reach: obstacles farther than this from a predicted position are left out, m.
        slack_weight: linear and quadratic penalty of a violated obstacle constraint, per metre.
        max_speed: cruise speed of the straight-line reference used when no reference is given
            (a plain target), m/s.
        max_accel: acceleration of that reference, m/s^2 (default 70 % of what the full tilt
            gives the ball).
        time_limit: the solver's time limit per step, s.
        n_commands: random commands sampled for identification.
        seed: sampling seed.
        model: a ready axis model (then nothing is sampled).
        geometry: the board (a :class:`maze.geometry.Geometry`); set it later with
            :meth:`set_geometry`; without one only the tilt constraints apply.

    Raises:
        ImportError: OSQP is not installed (``pip install osqp``, or ``pip install -e .[mpc]``).
    """

    name = "cmpc"

    def __init__(
        self,
        physics: Physics,
        horizon: int = 30,
        q_pos: float = 1.0,
        q_vel: float = 0.05,
        r: float = 0.002,
        r_rate: float = 0.05,
        terminal: float = 5.0,
        max_tilt: float | None = None,
        max_tilt_rate: float | None = None,
        lift_speed: float | None = None,
        wall_margin: float = 2e-4,
        hole_margin: float = 1e-3,
        n_obstacles: int = 3,
        reach: float = 0.03,
        slack_weight: float = 1e3,
        max_speed: float = 0.4,
        max_accel: float | None = None,
        time_limit: float = 0.008,
        n_commands: int = 1500,
        seed: int = 0,
        model: AxisModel | None = None,
        geometry=None,
    ) -> None:
        if osqp is None:
            raise ImportError("the cmpc controller needs the OSQP solver: pip install osqp "
                              "(or pip install -e .[mpc])")
        super().__init__(physics)
        from maze.actuator import DEFAULT_MAX_LIFT_SPEED

        if int(horizon) != horizon or horizon < 2:
            raise ValueError(f"horizon must be an integer >= 2, got {horizon!r}")
        for key, value in (("q_pos", q_pos), ("q_vel", q_vel), ("r", r), ("r_rate", r_rate),
                           ("terminal", terminal), ("slack_weight", slack_weight),
                           ("max_speed", max_speed), ("time_limit", time_limit),
                           ("reach", reach)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {value!r}")
        if q_pos <= 0 or max_speed <= 0:
            raise ValueError("q_pos and max_speed must be positive")
        self.h = int(horizon)
        if model is None:
            model = identify(load_or_collect(physics, SamplePlan(n_commands=int(n_commands),
                                                                 seed=int(seed))))
        self.model = model
        self.u_max = float(physics.max_tilt if max_tilt is None else max_tilt)
        self.rate_max = float(physics.max_speed if max_tilt_rate is None else max_tilt_rate)
        self.lift_speed = DEFAULT_MAX_LIFT_SPEED if lift_speed is None else float(lift_speed)
        self.wall_margin, self.hole_margin = float(wall_margin), float(hole_margin)
        self.n_obs, self.reach = int(n_obstacles), float(reach)
        self.max_speed = float(max_speed)
        acc = model.acc_per_rad * self.u_max
        self.max_accel = 0.7 * acc if max_accel is None else float(max_accel)
        self.radius = physics.radius
        self.geometry = geometry
        self.fallbacks = 0
        self.solves = 0
        self.solve_times: list[float] = []
        self._lqr = lqr_gain(model, (1.0, 0.04, 0.0), 0.05)[0]
        self._build(q_pos, q_vel, r, r_rate, terminal, slack_weight, time_limit)
        self.reset(None)

    # ------------------------------------------------------------------ set-up
    def set_geometry(self, geometry) -> None:
        """The board whose walls and holes constrain the ball (a ``maze.geometry.Geometry``)."""
        self.geometry = geometry

    def _build(self, q_pos, q_vel, r, r_rate, terminal, slack_weight, time_limit) -> None:
        """The QP's fixed parts: prediction matrices, Hessian, constraint pattern, solver."""
        A, B, h = self.model.A, self.model.B[:, 0], self.h
        # x_k = A^k x0 + sum_j A^(k-1-j) B u_j, k = 1..h: free response F and forced G.
        powers = [np.eye(3)]
        for _ in range(h):
            powers.append(A @ powers[-1])
        self._F = np.stack(powers[1:])  # (h, 3, 3)
        G = np.zeros((h, 3, h))
        for k in range(h):
            for j in range(k + 1):
                G[k, :, j] = powers[k - j] @ B
        self._Gp, self._Gv = G[:, 0, :], G[:, 1, :]  # (h, h) each
        w = np.ones(h)
        w[-1] = terminal
        self._wp, self._wv = q_pos * w, q_vel * w
        D = np.eye(h) - np.eye(h, k=-1)  # (u_k - u_{k-1}); u_{-1} enters the linear term
        H1 = (self._Gp.T * self._wp) @ self._Gp + (self._Gv.T * self._wv) @ self._Gv \
            + r * np.eye(h) + r_rate * D.T @ D
        self._D, self._r_rate = D, r_rate
        n_u, n_s = 2 * h, h
        self.n_var = n_u + n_s
        P = np.zeros((self.n_var, self.n_var))
        P[:h, :h] = P[h:n_u, h:n_u] = H1
        P[n_u:, n_u:] = np.eye(n_s) * slack_weight * 10.0
        self._q_slack = np.full(n_s, slack_weight)
        # Constraint rows: u bounds (2h), rate (2h), slack >= 0 (h), obstacles (h * n_obs).
        rows, cols, vals = [], [], []

        def add(r_, c_, v_):
            rows.append(r_)
            cols.append(c_)
            vals.append(v_)

        for i in range(n_u):
            add(i, i, 1.0)
        for axis in (0, 1):
            for k in range(h):
                rr = n_u + axis * h + k
                add(rr, axis * h + k, 1.0)
                if k > 0:
                    add(rr, axis * h + k - 1, -1.0)
        for k in range(n_s):
            add(2 * n_u + k, n_u + k, 1.0)
        self._obs_row0 = 2 * n_u + n_s
        start = len(vals)
        # Obstacle slot (k, m): n_x * Gp[k, :k+1] . u_x + n_y * Gp[k, :k+1] . u_y + s_k >= b.
        src_k, src_j, src_axis = [], [], []
        for k in range(h):
            for m in range(self.n_obs):
                rr = self._obs_row0 + k * self.n_obs + m
                for axis in (0, 1):
                    for j in range(k + 1):
                        add(rr, axis * h + j, 1.0)
                        src_k.append(k)
                        src_j.append(j)
                        src_axis.append(axis)
                add(rr, n_u + k, 1.0)
                src_k.append(-1)
                src_j.append(-1)
                src_axis.append(-1)
        self.n_con = self._obs_row0 + h * self.n_obs
        Acon = sp.csc_matrix((vals, (rows, cols)), shape=(self.n_con, self.n_var))
        # Map the obstacle entries' positions in CSC data order to their sources.
        coo_index = np.full((self.n_con, self.n_var), -1, dtype=np.int64)
        coo_index[np.array(rows[start:]), np.array(cols[start:])] = np.arange(len(vals) - start)
        Acsc = Acon.tocsc()
        Acsc.sort_indices()
        col_of = np.repeat(np.arange(self.n_var), np.diff(Acsc.indptr))
        order = coo_index[Acsc.indices, col_of]  # -1 for fixed entries
        self._ax = Acsc.data.copy()
        self._ax_pos = np.flatnonzero(order >= 0)
        src = order[self._ax_pos]
        self._src_k = np.array(src_k)[src]
        self._src_j = np.array(src_j)[src]
        self._src_axis = np.array(src_axis)[src]
        self._slot = (np.array(rows[start:])[src] - self._obs_row0)
        self._P = sp.triu(sp.csc_matrix(P)).tocsc()
        self._H1 = H1
        self._solver = osqp.OSQP(raise_error=False)
        self._l = np.full(self.n_con, -np.inf)
        self._u = np.full(self.n_con, np.inf)
        self._solver.setup(self._P, np.zeros(self.n_var), Acsc, self._l, self._u,
                           verbose=False, warm_starting=True, polishing=False, eps_abs=1e-5,
                           eps_rel=1e-5, max_iter=400, time_limit=float(time_limit),
                           check_termination=10)

    # ------------------------------------------------------------------ control
    def reset(self, obs: dict | None) -> None:
        self._u_prev = np.zeros(2)
        self._pred: np.ndarray | None = None

    def act(self, obs: dict, target_xy, reference: Reference | None = None) -> np.ndarray:
        """The action for this step.

        Args:
            obs: the env observation.
            target_xy: ``(2,)`` where to go (used when no reference is given: a straight-line
                reference that brakes to rest there).
            reference: the moving reference of the plan follower, or None.
        """
        target = self.target(target_xy)
        state = read_state(obs["observation"], self.dt)
        if reference is None:
            reference = straight_reference(state.pos, target, float(np.hypot(*state.vel)),
                                           self.max_speed, self.max_accel, self.dt, self.h)
        ref = reference.padded(self.h)
        t0 = time.perf_counter()
        u = self._solve(state, ref)
        self.solve_times.append(time.perf_counter() - t0)
        self.solves += 1
        if u is None:
            self.fallbacks += 1
            u = self._fallback(state, ref)
        self._u_prev = u
        return self.tilt_to_action(u)

    def _rate_limit(self, pos: np.ndarray) -> float:
        lever = max(abs(pos[0]) + abs(pos[1]), 1e-3)
        rate = self.rate_max if self.lift_speed is None else min(self.rate_max,
                                                                  self.lift_speed / lever)
        return rate * self.dt

    def _solve(self, state, ref: Reference) -> np.ndarray | None:
        h = self.h
        x0 = np.stack([np.array([state.pos[i], state.vel[i], state.tilt[i]]) for i in (0, 1)])
        free = np.einsum("kab,ib->ika", self._F, x0)  # (2 axes, h, 3)
        p0, v0 = free[:, :, 0], free[:, :, 1]
        q = np.zeros(self.n_var)
        for axis in (0, 1):
            ep = p0[axis] - ref.pos[:, axis]
            ev = v0[axis] - ref.vel[:, axis]
            lin = self._Gp.T @ (self._wp * ep) + self._Gv.T @ (self._wv * ev)
            lin[0] -= self._r_rate * self._u_prev[axis]  # the change from the last command
            q[axis * h:(axis + 1) * h] = lin
        q[2 * h:] = self._q_slack
        lo, hi = self._l, self._u
        lo[:2 * h], hi[:2 * h] = -self.u_max, self.u_max
        step = self._rate_limit(state.pos)
        lo[2 * h:4 * h], hi[2 * h:4 * h] = -step, step
        for axis in (0, 1):
            lo[2 * h + axis * h] = self._u_prev[axis] - step
            hi[2 * h + axis * h] = self._u_prev[axis] + step
        lo[4 * h:5 * h], hi[4 * h:5 * h] = 0.0, np.inf
        normals, bounds = self._obstacles(ref, p0)
        # b - n . p_free, with the slot inactive where there is no obstacle.
        nk = normals.reshape(h, self.n_obs, 2)
        rhs = bounds.reshape(h, self.n_obs) - (nk[:, :, 0] * p0[0][:, None]
                                               + nk[:, :, 1] * p0[1][:, None])
        active = np.isfinite(bounds.reshape(h, self.n_obs))
        lo[self._obs_row0:] = np.where(active, rhs, -np.inf).ravel()
        hi[self._obs_row0:] = np.inf
        ax = self._ax
        n_axis = np.where(self._src_axis == 0, normals[self._slot, 0], normals[self._slot, 1])
        ax[self._ax_pos] = np.where(self._src_k >= 0,
                                    n_axis * self._Gp[self._src_k, self._src_j], 1.0)
        self._solver.update(q=q, l=lo, u=hi, Ax=ax)
        res = self._solver.solve()
        status = res.info.status_val
        usable = status in (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        if not usable and status in (osqp.SolverStatus.OSQP_MAX_ITER_REACHED,
                                     osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED):
            usable = res.x is not None and np.isfinite(res.x).all() and res.info.prim_res < 1e-3
        if not usable or res.x is None or not np.isfinite(res.x[:2 * h]).all():
            self._pred = None
            return None
        ux, uy = res.x[:h], res.x[h:2 * h]
        self._pred = np.stack([p0[0] + self._Gp @ ux, p0[1] + self._Gp @ uy], axis=1)
        u = np.array([ux[0], uy[0]])
        return np.clip(u, -self.u_max, self.u_max)

    def _obstacles(self, ref: Reference, p_free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Half-planes ``n . p >= b`` of the nearest obstacles at each predicted step.

        Linearised at the previous solution's predicted path (shifted by a step), or at the
        reference where there is none. Returns ``(h * n_obs, 2)`` normals and ``(h * n_obs,)``
        bounds (``-inf`` for an unused slot).
        """
        h, m = self.h, self.n_obs
        normals = np.zeros((h * m, 2))
        bounds = np.full(h * m, -np.inf)
        g = self.geometry
        if g is None or m == 0:
            return normals, bounds
        if self._pred is not None:
            pts = np.vstack([self._pred[1:], self._pred[-1:]])
        else:
            pts = ref.pos.copy()
        cand_n, cand_b, cand_d, cand_k = [], [], [], []
        import shapely

        tree, _ = g._trees()
        if len(g.walls):
            pi, wi = tree.query(shapely.points(pts), predicate="dwithin", distance=self.reach)
            if len(pi):
                box = g.walls[wi]
                q = np.clip(pts[pi], box[:, :2], box[:, 2:])
                diff = pts[pi] - q
                d = np.hypot(diff[:, 0], diff[:, 1])
                ok = d > 1e-9  # a point inside a wall has no separating plane from it
                n = diff[ok] / d[ok, None]
                cand_n.append(n)
                cand_b.append((n * q[ok]).sum(axis=1) + self.radius + self.wall_margin)
                cand_d.append(d[ok] - self.radius)
                cand_k.append(pi[ok])
        hw, hh = g.half
        for axis, sign in ((0, 1), (0, -1), (1, 1), (1, -1)):  # the frame's four sides
            lim = hw if axis == 0 else hh
            d = lim - sign * pts[:, axis]
            near = np.flatnonzero(d < self.reach)
            if len(near):
                n = np.zeros((len(near), 2))
                n[:, axis] = -sign
                cand_n.append(n)
                cand_b.append(np.full(len(near), -lim + self.radius + self.wall_margin))
                cand_d.append(d[near] - self.radius)
                cand_k.append(near)
        if len(g.holes):
            diff = pts[:, None, :] - g.holes[None, :, :2]
            d = np.hypot(diff[..., 0], diff[..., 1])
            ki, hi_ = np.nonzero((d - g.holes[None, :, 2] < self.reach) & (d > 1e-9))
            if len(ki):
                n = diff[ki, hi_] / d[ki, hi_, None]
                cand_n.append(n)
                cand_b.append((n * g.holes[hi_, :2]).sum(axis=1) + g.holes[hi_, 2]
                              + self.hole_margin)
                cand_d.append(d[ki, hi_] - g.holes[hi_, 2])
                cand_k.append(ki)
        if not cand_n:
            return normals, bounds
        n_all, b_all = np.vstack(cand_n), np.concatenate(cand_b)
        d_all, k_all = np.concatenate(cand_d), np.concatenate(cand_k)
        order = np.lexsort((d_all, k_all))  # by step, nearest first
        k_sorted = k_all[order]
        first = np.searchsorted(k_sorted, np.arange(h))
        rank = np.arange(len(order)) - first[k_sorted]
        keep = rank < m
        slot = k_sorted[keep] * m + rank[keep]
        normals[slot] = n_all[order][keep]
        bounds[slot] = b_all[order][keep]
        return normals, bounds

    def _fallback(self, state, ref: Reference) -> np.ndarray:
        """The LQR law towards the first reference point, within the tilt and rate limits."""
        error = ref.pos[0] - state.pos
        u = self._lqr[0] * error - self._lqr[1] * (state.vel - ref.vel[0]) - self._lqr[2] * \
            state.tilt
        step = self._rate_limit(state.pos)
        u = np.clip(u, self._u_prev - step, self._u_prev + step)
        return np.clip(u, -self.u_max, self.u_max)

    @property
    def solve_time_stats(self) -> dict:
        """Median, p99 and max solve time per step (s), solves and fallbacks so far."""
        t = np.asarray(self.solve_times) if self.solve_times else np.zeros(1)
        return {"median_s": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
                "max_s": float(t.max()), "solves": self.solves, "fallbacks": self.fallbacks}
