"""A better model of the board from recorded data: the actuator's law and the ball's rolling.

:func:`controllers.mpc.identify` fits one linear model ``x' = A x + B u`` per axis to random
command samples by least squares. Over the samples' large command steps the actuator is mostly
saturated at its rate limit, so that fit is a compromise: its tilt pole is 0.83 where the actuator
halves the error every step when not saturated (0.5), and it believes a held command leaves the
tilt 7 % beyond it. Here each part gets its own structure, identified from the same kind of
recorded data (:class:`controllers.dynamics.Samples`):

- **Actuator** (:class:`ActuatorParams`): dead time (steps before the tilt answers a new command),
  play (the tilt settles ``backlash / 2`` short of the command, on the side it came from), the
  proportional gain of the servo where it is not saturated, its rate limit, and the rate and
  rate-change limits that shrink with the ball's distance ``L = |x| + |y|`` from the axes (a
  board that must not throw the ball), i.e. the law of :class:`maze.actuator.PidActuator`.
- **Ball** (:class:`BallParams`): the acceleration per unit ``sin(tilt)`` (5/7 g for a rolling
  solid sphere), the pull of the board's own angular acceleration, a rolling resistance (a
  constant deceleration against the motion) and a viscous term, by least squares on the free
  rolling parts; the wall bounce (restitution of the velocity normal to a wall) from the ball's
  hits on the walls in the same recordings.

:class:`BoardModel` simulates both (walls included), and :meth:`BoardModel.linear` gives the
small-signal linear model for the constrained MPC (its rate constraint keeps the actuator out of
saturation in closed loop, which is where the small-signal pole holds). :func:`prediction_error`
measures a model's one-second open-loop position error on held-out recordings.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from controllers.dynamics import Samples
from controllers.mpc import AxisModel

logger = logging.getLogger(__name__)

MAX_DELAY = 20  # steps: the longest dead time looked for


@dataclass(frozen=True)
class ActuatorParams:
    """The identified actuator law (per axis, both axes alike).

    Attributes:
        kp: proportional gain of the tilt servo, 1/s (the rate asked is ``kp * error``).
        max_rate: its rate limit, rad/s.
        lift_speed: the rate is also kept below ``lift_speed / L``, m/s (L: the ball's
            ``|x| + |y|``, m); inf for none.
        lift_accel: the rate changes by at most ``lift_accel / L`` per second, m/s^2; inf for
            none.
        delay: dead time, control steps.
        backlash: play, rad (the width of the dead band on a reversal).
    """

    kp: float
    max_rate: float
    lift_speed: float
    lift_accel: float
    delay: int
    backlash: float

    def rate(self, err, rate, lever, dt: float):
        """The tilt's rate over the next step, rad/s, for the error ``err`` between the
        command (past the play) and the tilt, the rate ``rate`` now and the ball's ``|x| + |y|``
        ``lever`` (m; arrays broadcast): the servo's ``kp * err`` within the rate and lift
        limits, braking in time to stop at the command, changing by at most the lift's
        acceleration."""
        vmax = np.minimum(self.max_rate, self.lift_speed / lever)
        amax = self.lift_accel / lever
        w = np.clip(self.kp * err, -vmax, vmax)
        brake = np.sqrt(2.0 * amax * np.abs(err))
        w = np.clip(w, -brake, brake)
        return np.clip(w, rate - amax * dt, rate + amax * dt)


@dataclass(frozen=True)
class BallParams:
    """The identified rolling of the ball.

    Attributes:
        gain: acceleration per unit ``sin(tilt)``, m/s^2 (5/7 g = 7.01 for a solid sphere).
        coupling: acceleration per unit tilt acceleration, m/s^2 per rad/s^2 (the plate turning
            under the ball's centre, which sits a radius above the axis).
        rolling: rolling resistance: a constant deceleration against the motion, m/s^2.
        damping: viscous deceleration per unit speed, 1/s.
        restitution: the share of the normal velocity kept in a wall hit at speed (above
            0.2 m/s; slower contacts do not bounce).
        radius: the ball's radius, m (its centre keeps it from the walls).
    """

    gain: float
    coupling: float
    rolling: float
    damping: float
    restitution: float
    radius: float


def _step_velocity(pos: np.ndarray, dt: float) -> np.ndarray:
    """``(..., T, 2)`` positions -> velocities over each step ``(p_k - p_{k-1}) / dt`` at
    ``k = 1 .. T-1``."""
    return np.diff(pos, axis=-2) / dt


def identify_actuator(samples: Samples) -> ActuatorParams:
    """The actuator law from the recorded tilts (see the module docstring).

    Raises:
        ValueError: too few command changes to see the actuator answer.
    """
    tilt, cmd, pos, dt = samples.tilt, samples.command, samples.pos, samples.dt
    c, t1 = tilt.shape[:2]
    if c < 5:
        raise ValueError(f"only {c} recorded commands; need at least 5 to identify the actuator")
    step = cmd[:, None, :] - tilt[:, :1, :]  # (C, 1, 2) the command's step
    moved = np.abs(tilt - tilt[:, :1, :]) > 2e-4  # (C, T+1, 2)
    big = np.abs(step[:, 0, :]) > math.radians(0.5)
    first = np.where(moved.any(axis=1), moved.argmax(axis=1), t1)  # (C, 2)
    delay = int(np.clip(np.median(first[big]) - 1, 0, MAX_DELAY)) if big.any() else 0
    # Play: settled, the tilt is short of the command by half the band, against the approach.
    settled = tilt[:, -10:, :].mean(axis=1)
    quiet = np.ptp(tilt[:, -10:, :], axis=1) < 1e-5
    sign = np.sign(step[:, 0, :])
    use = quiet & big
    backlash = float(max(-2.0 * np.mean(sign[use] * (settled[use] - cmd[use])), 0.0)) \
        if use.any() else 0.0
    if backlash < math.radians(0.005):
        backlash = 0.0
    # Rates and their changes, with the lever L = |x| + |y| of the ball.
    rate = np.diff(tilt, axis=1) / dt  # (C, T, 2): rate over step k -> k+1
    lever = np.maximum(np.abs(pos[:, :-1, 0]) + np.abs(pos[:, :-1, 1]), 1e-3)[..., None]
    lever = np.broadcast_to(lever, rate.shape)
    speed = np.abs(rate)
    max_rate = float(np.percentile(speed, 99.9))
    # The lift limit binds where L * rate is at its largest below the plain rate limit.
    lifted = speed < 0.97 * max_rate
    lift_speed = float(np.percentile((speed * lever)[lifted], 99.9)) if lifted.any() else math.inf
    if lift_speed * 1.0 >= max_rate * float(lever.max()):
        lift_speed = math.inf  # never binds on the recorded board
    change = np.abs(np.diff(rate, axis=1)) / dt
    lift_accel = float(np.percentile((change * lever[:, 1:]), 99.5))
    # The gain where the servo is not saturated: rate = kp * (target - tilt), the target being
    # the delayed command through the play.
    k = np.arange(t1 - 1)
    ok = (k >= delay + 1)[None, :, None] & (speed < 0.6 * np.minimum(max_rate,
                                                                       lift_speed / lever))
    target = cmd[:, None, :] - sign[:, None, :] * backlash / 2.0
    err = np.broadcast_to(target, tilt.shape)[:, :-1] - tilt[:, :-1]
    sel = ok & (np.abs(err) > 1e-4)
    kp = float(np.sum(rate[sel] * err[sel]) / np.sum(err[sel] ** 2)) if sel.any() else 1.0 / dt
    return ActuatorParams(kp=kp, max_rate=max_rate, lift_speed=lift_speed,
                          lift_accel=lift_accel, delay=delay, backlash=backlash)


def identify_ball(samples: Samples, radius: float, geometry=None) -> BallParams:
    """The ball's rolling (least squares on the free parts) and its wall bounce.

    Args:
        samples: the recordings.
        radius: the ball's radius, m.
        geometry: the recorded board (``maze.geometry.Geometry``); default the ``open`` layout
            the samples are taken on.
    """
    pos, tilt, dt = samples.pos, samples.tilt, samples.dt
    v = _step_velocity(pos, dt)  # (C, T, 2) at k = 1 .. T
    acc = np.diff(v, axis=1) / dt  # (C, T-1, 2): v_{k+1} - v_k, k = 1 .. T-1
    mid = 0.5 * (tilt[:, 1:-1] + tilt[:, 2:])  # tilt over the step k -> k+1
    talpha = (tilt[:, 2:] - 2 * tilt[:, 1:-1] + tilt[:, :-2]) / dt**2
    vk = v[:, :-1]
    clear = samples.clear[:, 2:] & samples.clear[:, 1:-1] & samples.clear[:, :-2]
    keep = np.broadcast_to(clear[..., None], acc.shape)
    keep = keep.copy()
    keep[:, : samples.settle_steps] = False
    y = acc[keep]
    reg = np.column_stack([np.sin(mid[keep]), talpha[keep], -np.tanh(vk[keep] / 0.005),
                           -vk[keep]])
    coef, *_ = np.linalg.lstsq(reg, y, rcond=None)
    gain, coupling, rolling, damping = (float(c) for c in coef)
    restitution = _restitution(pos, dt, radius, geometry)
    return BallParams(gain=gain, coupling=coupling, rolling=max(rolling, 0.0),
                      damping=max(damping, 0.0), restitution=restitution, radius=radius)


def _restitution(pos: np.ndarray, dt: float, radius: float, geometry=None) -> float:
    """The median share of the normal velocity kept in the recorded wall hits (the ball's centre
    reaching a wall's radius and turning back along that wall's normal)."""
    if geometry is None:
        from maze.layout import Maze

        geometry = Maze.named("open").geometry
    v = _step_velocity(pos, dt)
    flat = pos[:, 1:].reshape(-1, 2)
    gap = (geometry.wall_distance(flat) - radius).reshape(v.shape[:2])
    ratios = []
    for i, k in zip(*np.nonzero(gap[:, 2:-4] < 2e-4), strict=True):
        k = k + 2
        if gap[i, k - 1] < 2e-4:  # not the first step of a contact
            continue
        n = _wall_normal(geometry, pos[i, k + 1])
        vn0 = float(v[i, k - 1] @ n)  # arriving
        vn1 = float((v[i, k + 1:k + 4] @ n).max())  # leaving, before the tilt turns it back
        if vn0 < -0.2:  # a hit at speed (Bullet does not bounce slow contacts)
            ratios.append(-vn1 / vn0)
    if not ratios:
        return 0.0
    return float(np.clip(np.median(ratios), 0.0, 1.0))


def _wall_normal(geometry, xy: np.ndarray) -> np.ndarray:
    """The unit normal from the nearest wall (or frame side) towards ``xy``."""
    hw, hh = geometry.half
    best, normal = math.inf, np.zeros(2)
    for axis, lim in ((0, hw), (1, hh)):
        for sign in (1, -1):
            d = lim - sign * xy[axis]
            if d < best:
                best, normal = d, np.eye(2)[axis] * -sign
    if len(geometry.walls):
        w = geometry.walls
        q = np.clip(xy, w[:, :2], w[:, 2:])
        diff = xy - q
        d = np.hypot(diff[:, 0], diff[:, 1])
        i = int(np.argmin(d))
        if d[i] < best and d[i] > 1e-9:
            normal = diff[i] / d[i]
    return normal


@dataclass(frozen=True)
class BoardModel:
    """The identified actuator and ball, simulated together (walls included).

    Attributes:
        actuator: the actuator law.
        ball: the ball's rolling and bounce.
        dt: control period, s.
    """

    actuator: ActuatorParams
    ball: BallParams
    dt: float

    def simulate(self, pos0, vel0, tilt0, rate0, commands, past=None, geometry=None
                 ) -> np.ndarray:
        """Open-loop positions under a command sequence, vectorised over leading axes.

        Args:
            pos0: ``(..., 2)`` ball positions, m.
            vel0: ``(..., 2)`` ball velocities, m/s.
            tilt0: ``(..., 2)`` tilts, rad.
            rate0: ``(..., 2)`` tilt rates, rad/s.
            commands: ``(..., T, 2)`` commanded tilts, rad, one per step.
            past: ``(..., D, 2)`` the ``D = delay`` commands before the first (still on their
                way); default the first command.
            geometry: the board (``maze.geometry.Geometry``) for the walls; None: no walls.

        Returns:
            ``(..., T, 2)`` positions after each step, m.
        """
        a, b, dt = self.actuator, self.ball, self.dt
        cmds = np.asarray(commands, dtype=float)
        d = a.delay
        if d:
            past = (np.repeat(cmds[..., :1, :], d, axis=-2) if past is None
                    else np.asarray(past, dtype=float))
            cmds = np.concatenate([past, cmds], axis=-2)
        p, v = np.array(pos0, dtype=float), np.array(vel0, dtype=float)
        th, w = np.array(tilt0, dtype=float), np.array(rate0, dtype=float)
        out = np.zeros(cmds.shape[:-2] + (cmds.shape[-2] - d, 2))
        play = cmds[..., 0, :].copy()
        half = a.backlash / 2.0
        play = th + np.clip(play - th, -half, half) if half > 0 else play
        for k in range(out.shape[-2]):
            c = cmds[..., k, :]
            play = np.clip(play, c - half, c + half) if half > 0 else c
            lever = np.maximum(np.abs(p[..., :1]) + np.abs(p[..., 1:]), 1e-3)
            u = a.rate(play - th, w, lever, dt)
            th_new = th + u * dt
            alpha = (u - w) / dt
            mid = 0.5 * (th + th_new)
            acc = (b.gain * np.sin(mid) + b.coupling * alpha - b.rolling * np.tanh(v / 0.005)
                   - b.damping * v)
            v = v + acc * dt
            p = p + v * dt
            if geometry is not None:
                p, v = self._bounce(p, v, geometry)
            th, w = th_new, u
            out[..., k, :] = p
        return out

    def _bounce(self, p: np.ndarray, v: np.ndarray, geometry) -> tuple[np.ndarray, np.ndarray]:
        """Positions inside a wall's radius pushed out along its normal, the normal velocity
        turned back with the restitution."""
        r, e = self.ball.radius, self.ball.restitution
        flat_p, flat_v = p.reshape(-1, 2), v.reshape(-1, 2)
        gap = geometry.wall_distance(flat_p) - r
        for i in np.flatnonzero(gap < 0):
            n = _wall_normal(geometry, flat_p[i])
            flat_p[i] = flat_p[i] - gap[i] * n
            vn = flat_v[i] @ n
            if vn < 0:
                flat_v[i] = flat_v[i] - (1.0 + e) * vn * n
        return flat_p.reshape(p.shape), flat_v.reshape(v.shape)

    def linear(self) -> AxisModel:
        """The small-signal linear model ``x' = A x + B u`` over ``(p, v, tilt)`` (no dead time:
        the constrained MPC adds it as pending commands). The tilt halves... follows
        ``tilt' = (1 - kp dt) tilt + kp dt u``; the ball rolls with ``gain`` per radian."""
        dt, a, b = self.dt, self.actuator, self.ball
        pole = 1.0 - min(a.kp * dt, 1.0)
        g = b.gain
        # v' = (1 - damping dt) v + dt g (tilt + tilt') / 2, p' = p + dt v'
        A = np.array([[1.0, dt * (1 - b.damping * dt), dt * dt * g * (1 + pole) / 2],
                      [0.0, 1 - b.damping * dt, dt * g * (1 + pole) / 2],
                      [0.0, 0.0, pole]])
        B = np.array([[dt * dt * g * (1 - pole) / 2], [dt * g * (1 - pole) / 2], [1 - pole]])
        return AxisModel(A, B, np.zeros(3), dt)


def identify_board(samples: Samples, radius: float, geometry=None) -> BoardModel:
    """Actuator and ball identified from one set of recordings."""
    return BoardModel(identify_actuator(samples), identify_ball(samples, radius, geometry),
                      samples.dt)


def chains(samples: Samples) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """The recordings as continuous runs: a rollout continues the previous one where it starts
    in the state that one ended in (the samples restart the ball only near a wall).

    Returns:
        A list of ``(pos (N+1, 2), tilt (N+1, 2), command (N, 2), clear (N+1,))``: the command
        ``k`` is the one held over the step ``k -> k+1``.
    """
    pos, tilt, cmd, clear = samples.pos, samples.tilt, samples.command, samples.clear
    c, t1 = pos.shape[:2]
    out, start = [], 0
    for i in range(1, c + 1):
        if i < c and np.array_equal(pos[i, 0], pos[i - 1, -1]) and np.array_equal(
                tilt[i, 0], tilt[i - 1, -1]):
            continue
        idx = range(start, i)
        p = np.concatenate([pos[start, :1]] + [pos[j, 1:] for j in idx])
        th = np.concatenate([tilt[start, :1]] + [tilt[j, 1:] for j in idx])
        u = np.concatenate([np.repeat(cmd[j][None], t1 - 1, axis=0) for j in idx])
        ok = np.concatenate([clear[start, :1]] + [clear[j, 1:] for j in idx])
        out.append((p, th, u, ok))
        start = i
    return out


def prediction_error(samples: Samples, horizon: int = 100, model: BoardModel | None = None,
                     linear: AxisModel | None = None, geometry=None, stride: int = 20
                     ) -> dict[str, np.ndarray]:
    """One-second open-loop position errors of a model on recordings.

    Each window starts at a recorded state (positions, tilts, the commands on their way) and runs
    the model under the recorded commands for ``horizon`` steps, across command changes
    (:func:`chains`).

    Args:
        samples: held-out recordings (not those the model was identified from).
        horizon: steps of the prediction (100: one second).
        model: a :class:`BoardModel`, or None with ``linear``.
        linear: an :class:`~controllers.mpc.AxisModel` (today's least-squares model), started
            from the state a controller reads (``controllers.base.read_state``).
        geometry: the board, for walls (the :class:`BoardModel` bounces off them).
        stride: steps between window starts.

    Returns:
        ``{"error": (N,) metres at the horizon, "wall": (N,) bool, a wall was touched}``.
    """
    dt = samples.dt
    errors, walls = [], []
    for pos, tilt, cmd, clear in chains(samples):
        n = len(cmd)
        k0 = np.arange(MAX_DELAY + 3, n - horizon + 1, stride)
        if len(k0) == 0:
            continue
        window = k0[:, None] + np.arange(horizon)[None, :]
        command = cmd[window]  # (W, h, 2)
        truth = pos[k0 + horizon]
        walls.append(~clear[np.concatenate([window, window[:, -1:] + 1], axis=1)].all(axis=1))
        if model is not None:
            d = model.actuator.delay
            past = cmd[k0[:, None] - d + np.arange(d)[None, :]] if d else None
            p0, th0 = pos[k0], tilt[k0]
            v0 = (pos[k0] - pos[k0 - 1]) / dt
            w0 = (tilt[k0] - tilt[k0 - 1]) / dt
            pred = model.simulate(p0, v0, th0, w0, command, past=past, geometry=geometry)[:, -1]
        elif linear is not None:
            v0 = (3 * pos[k0] - 4 * pos[k0 - 1] + pos[k0 - 2]) / (2 * dt)
            x = np.stack([pos[k0], v0, tilt[k0]], axis=-1)  # (W, 2, 3)
            A, B = linear.A, linear.B[:, 0]
            for k in range(horizon):
                x = x @ A.T + command[:, k, :, None] * B
            pred = x[..., 0]
        else:
            raise ValueError("give a model or a linear model")
        errors.append(np.hypot(*(pred - truth).T))
    if not errors:
        raise ValueError(f"no run in the recordings is longer than {horizon} steps")
    return {"error": np.concatenate(errors), "wall": np.concatenate(walls)}


def nominal_actuator(physics) -> ActuatorParams:
    """The actuator law of a board's own parameters (no recordings): its ``pid`` gain, joint
    speed limit and the default lift limits, no dead time, no play."""
    from maze.actuator import DEFAULT_MAX_LIFT_SPEED, GRAVITY

    return ActuatorParams(kp=float(physics.pid_gains[0]), max_rate=float(physics.max_speed),
                          lift_speed=DEFAULT_MAX_LIFT_SPEED, lift_accel=GRAVITY, delay=0,
                          backlash=0.0)
