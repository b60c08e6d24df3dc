"""A constrained model-predictive controller that tracks a moving reference (DAQP).

The plan follower (:mod:`controllers.follow`) asks for a *moving* reference: where the ball should
be and how fast, over the next ``horizon`` control steps, along the plan and its speed profile.
This controller tracks it with a quadratic program solved every step:

- **Model.** Per axis ``x = (p, v, tilt)``, ``x' = A x + B u`` with ``u`` the commanded tilt,
  identified from the random-command samples: by least squares over all of them
  (:func:`controllers.mpc.identify`, the model the LQR ``mpc`` uses), or with
  ``model_fit="identified"`` the actuator's law and the ball's rolling identified apart and
  linearised where the rate constraint below keeps the actuator (:mod:`controllers.sysid`: a
  tilt that halves its error each step, 5/7 g per radian; half the one-second prediction
  error). Both axes share it. With ``adapt=True`` the prediction also runs through the
  actuator's dead time and a disturbance acceleration estimated during the run
  (:mod:`controllers.adapt`, offset-free MPC).
- **Cost.** Position and velocity errors against the reference, the command and its change.
- **Constraints.** The command stays within the env's full-scale tilt (hard); it changes by at
  most ``max_tilt_rate * dt`` per step (hard: the actuator's rate limit, shrunk with the ball's
  distance from the axes as the board's lift limit does); the ball keeps its radius from the
  walls and ``hole_margin`` outside the holes near its predicted path (soft). Obstacles enter as
  separating half-planes: for each predicted position, the nearest points of the nearest walls
  (rectangles) and holes (discs) give ``n . p >= n . q + clearance``. These are linear, exact for
  the geometry at the linearisation point, and keep the problem a QP; a slack per step with a
  large penalty keeps it feasible when the ball is already too close (it then pushes away).
- **Corridor constraints.** When the reference carries the plan's safe corridor
  (:mod:`planners.corridor`: convex free regions, exact at the plan's clearances), they replace
  the nearest-obstacle rows: every predicted position keeps to the corridor region of its step,
  a few linear rows per step (a rectangle's four sides, a fifth where a region is cut by a
  rounded corner). Sides facing a hole, and a region's reach, are hard: a ball that would
  overshoot a turn into a hole outside the corridor is braked before the turn. Only when they
  cannot all hold does DAQP relax them (its soft rows), and the controller counts it
  (``soft_solves``, ``soft_rows``); before that, a prediction that cannot reach the region its
  reference is in is held in the ball's own region (``holds``). Sides facing a wall give way
  with a slack priced like a few millimetres of tracking error: the wall itself stops the ball.
- **Solver.** DAQP, a dual active-set solver for small dense QPs, chosen by measurement: on 1200
  QPs recorded from episodes on ``classic`` and ``large`` (90 variables, 150 constraints) it took
  1.2 ms median / 3.2 ms p99 per solve with an objective within 1e-8 of an interior-point
  reference (Clarabel, 4.2 ms), against OSQP's 3.2-6.9 ms median / 33 ms p99 and objective gaps
  up to 10-50 % at its iteration limit, quadprog's 2.0 / 12.8 ms and ProxQP's 3.6 / 89 ms (all
  on the same loaded 2-core machine). The u and slack bounds are DAQP's simple bounds; the rate
  and obstacle rows are the general constraints, refilled each step.

If a solve fails (numerical trouble, or the iteration limit reached) the controller falls
back to the LQR law of :class:`controllers.mpc.MpcController` towards the reference and counts
the fallback (:attr:`fallbacks`); it never raises in the middle of an episode.

This is the fast tracking layer of a two-layer scheme (as in Gaber, Bi & D'Andrea 2024); the
slow obstacle-aware layer is the planner with its corridor and racing line
(:mod:`planners.trajectory`), or its speed profile (:func:`planners.speed_profile`).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from controllers.base import Controller, Physics, read_state
from controllers.dynamics import SamplePlan, load_or_collect
from controllers.mpc import AxisModel, identify, lqr_gain
from controllers.reference import (  # noqa: F401  (re-exported: older imports name them here)
    CREEP_DISTANCE,
    CREEP_SPEED,
    Reference,
    arrival_cap,
    straight_reference,
)

logger = logging.getLogger(__name__)

try:  # the solver is an optional extra: pip install -e .[mpc]
    import daqp
except ImportError:  # pragma: no cover - exercised by a test that hides the module
    daqp = None


_INF = 1e30  # DAQP's infinite bound
RECOVER_STEPS = 10  # steps over which a ball outside its corridor region is led back in
# p99 of the ball's distance from its reference's line (cross-track), per speed bin (upper edge,
# m/s; made non-decreasing), measured on the hard boards' tuning courses with the racing line
# (`python -m experiments.bench control --trajectory` prints it again, docs/control.md): a
# trajectory keeps this much more room from holes on the outer side of its turns, and is no
# faster than the bin whose error fits the room it has to a hole.
TRACKING_P99 = ((0.05, 0.0020), (0.10, 0.0026), (0.15, 0.0034), (0.20, 0.0037), (np.inf, 0.0040))


def _cross_track(p: np.ndarray, ref_pos: np.ndarray) -> float:
    """Distance from ``p`` to the line through the reference's first two points (the ball's
    sideways error), metres; to the first point where they coincide."""
    a = ref_pos[0]
    d = ref_pos[min(1, len(ref_pos) - 1)] - a
    n = float(np.hypot(*d))
    if n < 1e-9:
        return float(np.hypot(*(p - a)))
    return float(abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / n)


class ConstrainedMpcController(Controller):
    """Tracks a moving reference under tilt, tilt-rate, wall and hole constraints (DAQP).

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
        corridor_rows: rows of a reference's corridor region constrained per predicted step
            (the region's sides nearest the predicted position; a rectangle has four).
        wall_weight: weight of the squared give of a corridor's wall side, per m^2 (the
            position error's is ``q_pos``): a wall stops the ball itself, so its sides guide
            rather than bind; a large weight would push the ball off a wall towards a hole.
        max_speed: cruise speed of the straight-line reference used when no reference is given
            (a plain target), m/s.
        max_accel: acceleration of that reference, m/s^2 (default 70 % of what the full tilt
            gives the ball).
        iter_limit: the solver's iteration limit per step (an active-set iteration count, not a
            time: the same seed gives the same result on an idle or a busy machine; the
            episodes measured need at most a few hundred).
        time_limit: ignored (kept so that older configs still load): a wall-clock limit would
            make results depend on the machine's load.
        n_commands: random commands sampled for identification.
        seed: sampling seed.
        model: a ready axis model (then nothing is sampled).
        geometry: the board (a :class:`maze.geometry.Geometry`); set it later with
            :meth:`set_geometry`; without one only the tilt constraints apply.
        adapt: estimate during the run what the model gets wrong and predict with it
            (:class:`controllers.adapt.Adaptation`: the actuator's dead time, through the
            commands still on their way, and a disturbance acceleration per axis, offset-free).
        adapt_params: keyword arguments of :class:`controllers.adapt.Adaptation`.
        model_fit: how the model is identified from the samples: ``"least_squares"`` (one
            linear fit over all samples, :func:`controllers.mpc.identify`) or ``"identified"``
            (the actuator's law and the ball's rolling identified apart, linearised where the
            rate constraint keeps the actuator: :meth:`controllers.sysid.BoardModel.linear`;
            half the one-second prediction error, a third of the wall hits on the suite).

    Raises:
        ImportError: DAQP is not installed (``pip install daqp``, or ``pip install -e .[mpc]``).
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
        corridor_rows: int = 6,
        wall_weight: float = 5.0,
        max_speed: float = 0.4,
        max_accel: float | None = None,
        iter_limit: int = 2000,
        time_limit: float | None = None,
        n_commands: int = 1500,
        seed: int = 0,
        model: AxisModel | None = None,
        geometry=None,
        adapt: bool = False,
        adapt_params: dict | None = None,
        model_fit: str = "least_squares",
    ) -> None:
        if daqp is None:
            raise ImportError("the cmpc controller needs the DAQP solver: pip install daqp "
                              "(or pip install -e .[mpc])")
        super().__init__(physics)
        from maze.actuator import DEFAULT_MAX_LIFT_SPEED

        if int(horizon) != horizon or horizon < 2:
            raise ValueError(f"horizon must be an integer >= 2, got {horizon!r}")
        for key, value in (("q_pos", q_pos), ("q_vel", q_vel), ("r", r), ("r_rate", r_rate),
                           ("terminal", terminal), ("slack_weight", slack_weight),
                           ("max_speed", max_speed),
                           ("reach", reach)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {value!r}")
        if isinstance(iter_limit, bool) or int(iter_limit) != iter_limit or iter_limit < 1:
            raise ValueError(f"iter_limit must be a positive integer, got {iter_limit!r}")
        if time_limit is not None:
            logger.warning("cmpc: time_limit=%s is ignored; the solver stops after iter_limit=%d "
                           "iterations (results do not depend on the machine's load)",
                           time_limit, int(iter_limit))
        if q_pos <= 0 or max_speed <= 0:
            raise ValueError("q_pos and max_speed must be positive")
        self.h = int(horizon)
        samples = None
        if model_fit not in ("least_squares", "identified"):
            raise ValueError(f"model_fit must be 'least_squares' or 'identified', got "
                             f"{model_fit!r}")
        if model is None:
            samples = load_or_collect(physics, SamplePlan(n_commands=int(n_commands),
                                                          seed=int(seed)))
            if model_fit == "identified":
                from controllers.sysid import identify_board

                model = identify_board(samples, physics.radius).linear()
            else:
                model = identify(samples)
        self.model = model
        self.u_max = float(physics.max_tilt if max_tilt is None else max_tilt)
        self.rate_max = float(physics.max_speed if max_tilt_rate is None else max_tilt_rate)
        self.lift_speed = DEFAULT_MAX_LIFT_SPEED if lift_speed is None else float(lift_speed)
        self.wall_margin, self.hole_margin = float(wall_margin), float(hole_margin)
        self.n_obs, self.reach = int(n_obstacles), float(reach)
        if isinstance(corridor_rows, bool) or int(corridor_rows) != corridor_rows or \
                corridor_rows < 3:
            raise ValueError(f"corridor_rows must be an integer >= 3, got {corridor_rows!r}")
        self.n_cor = int(corridor_rows)
        if not (math.isfinite(wall_weight) and wall_weight > 0):
            raise ValueError(f"wall_weight must be a positive number, got {wall_weight!r}")
        self.wall_weight = float(wall_weight)
        self.assign = "reference"
        self.max_speed = float(max_speed)
        acc = model.acc_per_rad * self.u_max
        self.max_accel = 0.7 * acc if max_accel is None else float(max_accel)
        self.radius = physics.radius
        self.geometry = geometry
        self.fallbacks = 0
        self.solves = 0
        self.corridor_solves = 0  # solves with corridor rows
        self.holds = 0  # ... whose assignment was infeasible: held in the ball's region instead
        self.soft_solves = 0  # ... whose hard rows were infeasible even so (some relaxed)
        self.soft_rows = 0  # corridor rows relaxed in those solves, in all
        self.iter_limit_hits = 0  # solves stopped by the iteration limit (then a fallback)
        self.solve_times: list[float] = []  # wall-clock seconds per step (set-up + solve)
        self.solve_cpu: list[float] = []  # CPU seconds of this thread per step
        self.deviations: list[tuple[float, float]] = []  # (speed m/s, cross-track error m)
        self._lqr = lqr_gain(model, (1.0, 0.04, 0.0), 0.05)[0]
        self._delay = 0  # steps of dead time the prediction goes through (adaptation)
        self._disturbance = np.zeros(2)  # m/s^2 per axis, entering the prediction
        self._build_args = (q_pos, q_vel, r, r_rate, terminal, slack_weight, int(iter_limit))
        self._build(*self._build_args)
        self.adaptation = None
        if adapt:
            from controllers.adapt import Adaptation
            from controllers.sysid import identify_board, nominal_actuator

            board = identify_board(samples, physics.radius) if samples is not None else None
            self.adaptation = Adaptation(
                model, board.actuator if board is not None else nominal_actuator(physics),
                ball=board.ball if board is not None else None, radius=self.radius,
                geometry=geometry, **(adapt_params or {}))
        self.reset(None)

    # ------------------------------------------------------------------ set-up
    def set_geometry(self, geometry) -> None:
        """The board whose walls and holes constrain the ball (a ``maze.geometry.Geometry``)."""
        self.geometry = geometry
        if getattr(self, "adaptation", None) is not None:
            self.adaptation.geometry = geometry

    def _build(self, q_pos, q_vel, r, r_rate, terminal, slack_weight, iter_limit) -> None:
        """The QP's fixed parts: prediction matrices, Hessian, constraint pattern, solver."""
        A, B, h = self.model.A, self.model.B[:, 0], self.h
        # x_k = A^k x0 + sum_j A^(k-1-j) B u_(j-d), k = 1..h: free response F and forced G (a
        # dead time of d steps: u_j acts from step j + d on; the d commands sent before it are
        # still on their way, see _pending), and the response Gd to a constant acceleration.
        powers = [np.eye(3)]
        for _ in range(h):
            powers.append(A @ powers[-1])
        self._F = np.stack(powers[1:])  # (h, 3, 3)
        d = self._delay
        G = np.zeros((h, 3, h))
        for k in range(h):
            for j in range(k + 1 - d):
                G[k, :, j] = powers[k - j - d] @ B
        self._Gp, self._Gv = G[:, 0, :], G[:, 1, :]  # (h, h) each
        self._Gu = np.zeros((h, d, 3))  # pending command j (oldest first) -> x_k
        for k in range(h):
            for j in range(min(d, k + 1)):
                self._Gu[k, j] = powers[k - j] @ B
        bd = np.array([0.5 * self.dt**2, self.dt, 0.0])
        self._Gd = np.cumsum(np.stack([powers[k] @ bd for k in range(h)]), axis=0)  # (h, 3)
        w = np.ones(h)
        w[-1] = terminal
        self._wp, self._wv = q_pos * w, q_vel * w
        D = np.eye(h) - np.eye(h, k=-1)  # (u_k - u_{k-1}); u_{-1} enters the linear term
        H1 = (self._Gp.T * self._wp) @ self._Gp + (self._Gv.T * self._wv) @ self._Gv \
            + r * np.eye(h) + r_rate * D.T @ D
        self._D, self._r_rate = D, r_rate
        n_u, n_s = 2 * h, h
        self.n_var = n_u + n_s
        H = np.zeros((self.n_var, self.n_var))
        H[:h, :h] = H[h:n_u, h:n_u] = H1
        H[n_u:, n_u:] = np.eye(n_s) * slack_weight * 10.0
        self._H = H
        self._q_slack = np.full(n_s, slack_weight)
        # With a corridor, the slack is the give of its wall sides: priced like a few mm of
        # tracking error (a large price would let a side's slight slant steer the ball along it)
        self._H_cor = H.copy()
        self._H_cor[n_u:, n_u:] = np.eye(n_s) * self.wall_weight
        self._q_slack_cor = np.zeros(n_s)
        # Simple bounds (u and slack, DAQP's first n_var bounds), then the general rows:
        # the rate of each axis (2h), the obstacle slots (h * n_obs) and the corridor slots
        # (h * n_cor).
        n_gen = n_u + h * self.n_obs + h * self.n_cor
        A = np.zeros((n_gen, self.n_var))
        for axis in (0, 1):
            for k in range(h):
                A[axis * h + k, axis * h + k] = 1.0
                if k > 0:
                    A[axis * h + k, axis * h + k - 1] = -1.0
        self._A = A
        self._obs_row0 = n_u
        # Obstacle slot (k, m): n_x * Gp[k] . u_x + n_y * Gp[k] . u_y + s_k >= b.
        slot_k = np.repeat(np.arange(h), self.n_obs)
        self._slot_rows = n_u + np.arange(h * self.n_obs)
        self._slot_gp = self._Gp[slot_k]  # (h * n_obs, h)
        A[self._slot_rows, n_u + slot_k] = 1.0
        # Corridor slot (k, m): a_x * Gp[k] . u_x + a_y * Gp[k] . u_y <= b - a . p_free[k],
        # hard while the problem is feasible; DAQP's soft rows (sense 8) are relaxed only when
        # the hard ones cannot all hold (then counted).
        cor_k = np.repeat(np.arange(h), self.n_cor)
        self._cor_k = cor_k
        self._cor_rows = n_u + h * self.n_obs + np.arange(h * self.n_cor)
        self._cor_gp = self._Gp[cor_k]  # (h * n_cor, h)
        self.n_con = self.n_var + n_gen
        self._up = np.full(self.n_con, _INF)
        self._lo = np.full(self.n_con, -_INF)
        self._sense = np.zeros(self.n_con, dtype=np.intc)
        self._sense[self.n_var + self._cor_rows] = 8
        self._iter_limit = int(iter_limit)

    # ------------------------------------------------------------------ control
    def reset(self, obs: dict | None) -> None:
        self._u_prev = np.zeros(2)
        self._pred: np.ndarray | None = None
        self._corridor = None  # the corridor being followed, and the ball's region in it
        self._region = 0
        self._assigned: np.ndarray | None = None  # (h,) region of each predicted step
        if self.adaptation is not None:
            self.adaptation.reset()
            self._adapt_to(0, np.zeros(2))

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
        else:
            self.deviations.append((float(np.hypot(*state.vel)), _cross_track(state.pos,
                                                                               reference.pos)))
        ref = reference.padded(self.h)
        t0, c0 = time.perf_counter(), time.thread_time()
        if self.adaptation is not None:
            self.adaptation.update(state)
            self._adapt_to(self.adaptation.delay, self.adaptation.disturbance)
            state = self.adaptation.filtered(state)
        u = self._solve(state, ref)
        self.solve_times.append(time.perf_counter() - t0)
        self.solve_cpu.append(time.thread_time() - c0)
        self.solves += 1
        if u is None:
            self.fallbacks += 1
            u = self._fallback(state, ref)
        self._u_prev = u
        if self.adaptation is not None:
            self.adaptation.command_sent(np.clip(u, -self.max_tilt, self.max_tilt))
        return self.tilt_to_action(u)

    @staticmethod
    def tracking_error(speed) -> np.ndarray:
        """How far the ball strays from its reference's line at speed(s) ``speed`` (m/s): the
        measured p99 (:data:`TRACKING_P99`), metres. A trajectory for this controller keeps that
        much more room from holes on the outer side of its turns."""
        v = np.asarray(speed, dtype=float)
        edges = np.array([e for e, _ in TRACKING_P99])
        errs = np.array([e for _, e in TRACKING_P99])
        return errs[np.minimum(np.searchsorted(edges, v), len(errs) - 1)]

    def tracking_stats(self, bins=(0.05, 0.10, 0.15, 0.20, np.inf)) -> list[dict]:
        """The cross-track error measured so far per speed bin: ``[{"upto": m/s, "n",
        "p50_m", "p99_m"}]`` (bins without samples left out)."""
        if not self.deviations:
            return []
        v, e = np.asarray(self.deviations).T
        out, lo = [], 0.0
        for hi in bins:
            sel = (v >= lo) & (v < hi)
            if sel.any():
                out.append({"upto": float(hi), "n": int(sel.sum()),
                            "p50_m": float(np.median(e[sel])),
                            "p99_m": float(np.percentile(e[sel], 99))})
            lo = hi
        return out

    def _adapt_to(self, delay: int, disturbance: np.ndarray) -> None:
        """Predict through ``delay`` steps of dead time and with a constant ``disturbance``
        acceleration per axis (m/s^2) from now on."""
        self._disturbance = np.asarray(disturbance, dtype=np.float64)
        if delay != self._delay:
            self._delay = min(int(delay), self.h - 1)
            self._build(*self._build_args)

    def _pending(self) -> np.ndarray:
        """``(2 axes, h, 3)`` the response to what the model knows is coming: the commands sent
        and still on their way, and the disturbance."""
        out = self._Gd[None, :, :] * self._disturbance[:, None, None]
        if self._delay:
            past = self.adaptation.pending()[-self._delay:]  # (d, 2)
            out = out + np.einsum("kja,ji->ika", self._Gu, past)
        return out

    def lag_at(self, xy) -> np.ndarray:
        """Seconds this controller needs to swing the tilt across its whole range at board
        point(s) ``(..., 2)``: the rate limit there (which the lift limit lowers away from the
        axes) plus the actuator's settling (about 30 ms). The plan follower gives it to the speed
        profile, so corners are taken no faster than the board can be turned."""
        xy = np.asarray(xy, dtype=float)
        lever = np.maximum(np.abs(xy[..., 0]) + np.abs(xy[..., 1]), 1e-3)
        rate = np.full(lever.shape, self.rate_max)
        if self.lift_speed is not None:
            rate = np.minimum(rate, self.lift_speed / lever)
        return 2.0 * self.u_max / rate + 0.03

    def jerk_at(self, xy) -> np.ndarray:
        """The fastest change of the ball's acceleration per axis at board point(s) ``(..., 2)``,
        m/s^3: the tilt's rate limit there (the lift limit lowers it away from the axes) times
        the acceleration per radian of tilt. A trajectory for this controller keeps to it."""
        xy = np.asarray(xy, dtype=float)
        lever = np.maximum(np.abs(xy[..., 0]) + np.abs(xy[..., 1]), 1e-3)
        rate = np.full(lever.shape, self.rate_max)
        if self.lift_speed is not None:
            rate = np.minimum(rate, self.lift_speed / lever)
        return self.model.acc_per_rad * rate

    def _rate_limit(self, pos: np.ndarray) -> float:
        lever = max(abs(pos[0]) + abs(pos[1]), 1e-3)
        rate = self.rate_max if self.lift_speed is None else min(self.rate_max,
                                                                  self.lift_speed / lever)
        return rate * self.dt

    def _solve(self, state, ref: Reference) -> np.ndarray | None:
        h = self.h
        x0 = np.stack([np.array([state.pos[i], state.vel[i], state.tilt[i]]) for i in (0, 1)])
        free = np.einsum("kab,ib->ika", self._F, x0)  # (2 axes, h, 3)
        if self.adaptation is not None:
            free = free + self._pending()
        p0, v0 = free[:, :, 0], free[:, :, 1]
        q = np.zeros(self.n_var)
        for axis in (0, 1):
            ep = p0[axis] - ref.pos[:, axis]
            ev = v0[axis] - ref.vel[:, axis]
            lin = self._Gp.T @ (self._wp * ep) + self._Gv.T @ (self._wv * ev)
            lin[0] -= self._r_rate * self._u_prev[axis]  # the change from the last command
            q[axis * h:(axis + 1) * h] = lin
        corridor = ref.corridor
        q[2 * h:] = self._q_slack if corridor is None else self._q_slack_cor
        up, lo = self._up, self._lo
        n_u = 2 * h
        up[:n_u], lo[:n_u] = self.u_max, -self.u_max
        up[n_u:self.n_var], lo[n_u:self.n_var] = _INF, 0.0
        step = self._rate_limit(state.pos)
        rate = slice(self.n_var, self.n_var + n_u)
        up[rate], lo[rate] = step, -step
        for axis in (0, 1):
            up[self.n_var + axis * h] = self._u_prev[axis] + step
            lo[self.n_var + axis * h] = self._u_prev[axis] - step
        A = self._A
        cor_rows = slice(self.n_var + self._cor_rows[0], self.n_var + self._cor_rows[-1] + 1)
        obs_rows = slice(self.n_var + n_u, self.n_var + n_u + h * self.n_obs)
        H = self._H if corridor is None else self._H_cor
        if corridor is not None:
            # The corridor replaces the nearest-obstacle rows: its regions are free, exactly.
            lo[obs_rows], up[obs_rows] = -_INF, _INF
            hard = self._fill_corridor(state, ref, p0, hold=False)
            x, exitflag = self._daqp(H, q, A, up, lo)
            if exitflag == 2:
                # Infeasible: the ball cannot be where the assignment asks in time. Ask it to
                # stay in its own region over the whole horizon instead (it slows down there)
                # before any hard side gives way.
                self.holds += 1
                hard = self._fill_corridor(state, ref, p0, hold=True)
                x, exitflag = self._daqp(H, q, A, up, lo)
        else:
            lo[cor_rows], up[cor_rows] = -_INF, _INF
            normals, bounds = self._obstacles(ref, p0)
            # n . (p_free + Gp u) + s >= b  ->  n_x Gp u_x + n_y Gp u_y + s >= b - n . p_free
            nk = normals.reshape(h, self.n_obs, 2)
            rhs = bounds.reshape(h, self.n_obs) - (nk[:, :, 0] * p0[0][:, None]
                                                   + nk[:, :, 1] * p0[1][:, None])
            active = np.isfinite(bounds)
            rows = self._slot_rows
            A[rows, :h] = normals[:, :1] * self._slot_gp
            A[rows, h:n_u] = normals[:, 1:] * self._slot_gp
            lo[obs_rows] = np.where(active, rhs.ravel(), -_INF)
            up[obs_rows] = _INF
            x, exitflag = self._daqp(H, q, A, up, lo)
        if exitflag < 1 or not np.isfinite(x[:n_u]).all():
            self._pred = None
            return None
        if corridor is not None:
            self.corridor_solves += 1
            viol = A[self._cor_rows, :n_u] @ x[:n_u] - up[cor_rows]
            n_viol = int(((viol > 1e-7) & hard).sum())
            if exitflag == 2 or n_viol:  # hard rows infeasible: some were relaxed
                self.soft_solves += 1
                self.soft_rows += n_viol
        ux, uy = x[:h], x[h:n_u]
        self._pred = np.stack([p0[0] + self._Gp @ ux, p0[1] + self._Gp @ uy], axis=1)
        u = np.array([ux[0], uy[0]])
        return np.clip(u, -self.u_max, self.u_max)

    def _daqp(self, H, q, A, up, lo) -> tuple[np.ndarray, int]:
        x, _, exitflag, _ = daqp.solve(H, q, A, up, lo, self._sense, iter_limit=self._iter_limit)
        if exitflag == -4:  # DAQP: iteration limit
            self.iter_limit_hits += 1
        return np.asarray(x), int(exitflag)

    def _fill_corridor(self, state, ref: Reference, p0: np.ndarray, hold: bool) -> np.ndarray:
        """Write the corridor rows of this step into the QP; returns which rows are hard."""
        h, n_u = self.h, 2 * self.h
        A, up, lo = self._A, self._up, self._lo
        cor_rows = slice(self.n_var + self._cor_rows[0], self.n_var + self._cor_rows[-1] + 1)
        a_rows, b_rows, soft = self._corridor_rows(state, ref, p0, hold)
        A[self._cor_rows, :h] = a_rows[:, :1] * self._cor_gp
        A[self._cor_rows, h:n_u] = a_rows[:, 1:] * self._cor_gp
        A[self._cor_rows, n_u + self._cor_k] = np.where(soft, -1.0, 0.0)
        k = self._cor_k
        rhs = b_rows - (a_rows[:, 0] * p0[0][k] + a_rows[:, 1] * p0[1][k])
        used = np.isfinite(b_rows)
        up[cor_rows] = np.where(used, rhs, _INF)
        lo[cor_rows] = -_INF
        return used & ~soft

    def _corridor_rows(self, state, ref: Reference, p_free: np.ndarray, hold: bool = False
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows ``a . p_k <= b`` keeping each predicted position in its corridor region.

        The ball's own region is the reference's at its first step (or the latest region before
        that one which holds the ball: regions overlap, and a ball is never put ahead of its
        reference). Step ``k`` keeps to the reference's region at ``k``, but moves on by at
        most one region per step from the ball's (so the prediction passes from region to
        region through their overlaps). When that cannot hold (the ball is late), the whole
        prediction is held in the ball's region instead (``hold``: it slows down there), by the
        region's sides facing holes and walls only (its reach is no danger, and a ball that
        cannot stop in time may leave through it into the next region). Each region's sides
        nearest the predicted position (the previous solution's, shifted by a step; the
        reference where there is none) fill the ``n_cor`` slots of its step; wall
        sides are moved out to the ball's radius (it may touch a wall), hole sides keep the
        corridor's hole clearance. A ball already outside its own region by ``d`` (a side it
        violates now) gets that side moved out by ``d`` at the first step and back to its place
        over ``RECOVER_STEPS``.

        Sides facing a wall (or the frame) may give way with the step's slack (priced like a
        few mm of tracking error, ``wall_weight``): the wall itself stops the ball there. Sides
        facing a hole, and the
        region's own reach (beyond which a hole may lie), are hard; only when they cannot all
        hold does the solver relax them (DAQP's soft rows), and the controller counts it.

        Returns:
            ``(h * n_cor, 2)`` normals, ``(h * n_cor,)`` bounds (``inf`` in unused slots) and
            ``(h * n_cor,)`` bool: the rows that may give way (wall sides).
        """
        from planners.corridor import EXTENT, WALL

        h, m = self.h, self.n_cor
        cor = ref.corridor
        if cor is not self._corridor:  # a new plan
            self._corridor = cor
            self._pred = None
        # The ball's region: the reference's at its first step, or the latest region before it
        # that holds the ball (regions overlap; a ball is never put ahead of its reference).
        j_ref = int(ref.regions[0])
        j = cor.locate(state.pos, first=j_ref - 3, last=j_ref, tol=1e-6)
        self._region = j if j >= 0 else j_ref
        if self._pred is not None:
            pts = np.vstack([self._pred[1:], self._pred[-1:]])
        else:
            pts = ref.pos
        wall = cor.clearance - self.radius  # the ball may touch a wall (not fall)
        a_out = np.zeros((h * m, 2))
        b_out = np.full(h * m, np.inf)
        soft = np.zeros(h * m, dtype=bool)
        assigned = np.zeros(h, dtype=np.int64)
        j_prev = self._region
        for k in range(h if not hold else 0):
            if self.assign == "prediction":
                hi = max(j_prev, int(ref.regions[k]))
                j = j_prev
                for cand in range(hi, j_prev, -1):
                    if cor.regions[cand].contains(pts[k], 1e-6):
                        j = cand
                        break
            else:  # the reference's region, at most one region further per step
                j = min(max(j_prev, int(ref.regions[k])), j_prev + 1)
            assigned[k] = j_prev = j
        if hold:  # every step in the ball's own region
            assigned[:] = self._region
        self._assigned = assigned
        for j in np.unique(assigned):
            ks = np.flatnonzero(assigned == j)
            A_j, b_j = cor.regions[j].relaxed(wall=max(wall, 0.0))
            kind = cor.regions[j].kind
            if hold:  # held in its region: only the sides that keep it from holes, and walls
                side = kind != EXTENT
                A_j, b_j, kind = A_j[side], b_j[side], kind[side]
            if len(b_j) > m:  # the sides nearest the predicted positions
                gap = (b_j[None, :] - pts[ks] @ A_j.T).min(axis=0)
                keep = np.argsort(gap, kind="stable")[:m]
                A_j, b_j, kind = A_j[keep], b_j[keep], kind[keep]
            n = len(b_j)
            out = np.maximum(A_j @ state.pos - b_j, 0.0) if j == self._region else None
            for k in ks:
                a_out[k * m:k * m + n] = A_j
                b_out[k * m:k * m + n] = b_j
                soft[k * m:k * m + n] = kind == WALL
                if out is not None and k < RECOVER_STEPS:
                    # a ball already outside its region by d (noise, a bump) is let back in
                    # over a few steps instead of asking for the impossible at once
                    b_out[k * m:k * m + n] += out * (1.0 - (k + 1) / RECOVER_STEPS)
        return a_out, b_out, soft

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
        """Median, p99 and max time per step (s; wall clock, and CPU of this thread, which a
        busy machine does not inflate), solves and fallbacks so far (``iter_limit_hits`` of
        them stopped by the iteration limit); solves with corridor rows, those whose hard rows
        were infeasible (``soft_solves``) and the rows relaxed in them (``soft_rows``)."""
        t = np.asarray(self.solve_times) if self.solve_times else np.zeros(1)
        c = np.asarray(self.solve_cpu) if self.solve_cpu else np.zeros(1)
        return {"median_s": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
                "max_s": float(t.max()), "cpu_median_s": float(np.median(c)),
                "cpu_p99_s": float(np.percentile(c, 99)), "solves": self.solves,
                "fallbacks": self.fallbacks, "iter_limit_hits": self.iter_limit_hits,
                "corridor_solves": self.corridor_solves, "holds": self.holds,
                "soft_solves": self.soft_solves,
                "soft_rows": self.soft_rows}
