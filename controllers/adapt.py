"""Online adaptation of a prediction model: what it gets wrong, estimated during the run.

The constrained MPC (:mod:`controllers.cmpc`) predicts with a model identified once, on the
nominal board. A real board differs (:mod:`maze.perturb`): its base is not level, its motors are
later, its plate is not flat. :class:`Adaptation` estimates, from what the controller sees and the
commands it sent:

- **the lag**: the dead time between a command and the tilt's answer, in control steps. A bank
  of one-step predictors of the tilt, one per candidate dead time ``0 .. max_delay``, each running
  the actuator's identified law (:func:`controllers.sysid.identify_actuator`) on the command sent
  that many steps earlier; their squared errors are averaged with a forgetting time of
  ``delay_memory_s``, and the estimate moves to the best one when it beats the current one
  clearly (a late camera looks the same and is handled the same way: the state seen is old, the
  commands since are still on their way).
- **a disturbance** on each axis (offset-free MPC, Maeder, Borrelli & Morari 2009): a constant
  acceleration the model does not know -- a mis-levelled base (0.5 degrees: 0.061 m/s^2), the
  local slope of a warped plate, a gain error at a steady tilt -- as a third state of a Kalman
  filter over ``(p, v, d)`` per axis. The filter runs the ball's identified rolling
  (:class:`controllers.sysid.BallParams`) on the tilts *seen* before and after each step, so what
  the actuator does differently is not taken for a disturbance of the ball; it is measured by the
  seen position. The steady-state gain is computed once (a discrete Riccati equation), so an
  update is a few multiplications. Near a wall (where the wall, not the model, moves the ball)
  and on an innovation beyond ``gate`` standard deviations the disturbance is held.
- **the gain** of the ball's answer to the tilt, as a slow least-squares ratio of the seen to the
  predicted velocity change where the tilt is large (reported; a large error is a sign of a
  model identified for another ball).

The controller adds the disturbance to its prediction (a constant input over the horizon) and
predicts through the pending commands (:meth:`pending`). Everything is reset per episode, so an
episode's result does not depend on the ones before it.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque

import numpy as np
from scipy.linalg import solve_discrete_are

from controllers.base import State
from controllers.mpc import AxisModel
from controllers.sysid import ActuatorParams, BallParams

G57 = 5.0 / 7.0 * 9.81  # rolling acceleration of a solid sphere per radian of slope, m/s^2


class Adaptation:
    """Estimates the dead time and a disturbance acceleration per axis during a run.

    Args:
        model: the controller's per-axis model (``x = (p, v, tilt)``).
        actuator: the actuator's identified law (for the dead-time predictors).
        ball: the ball's identified rolling (for the disturbance filter); None: a rolling solid
            sphere (5/7 g per radian, no resistance).
        max_delay: longest dead time looked for, control steps.
        delay_memory_s: forgetting time of the dead-time predictors' errors, s.
        delay_margin: the estimate moves only to a predictor whose error is below this share of
            the current one's.
        position_noise: standard deviation of the seen position, m (the filter's measurement).
        velocity_noise: per-step standard deviation of the model's velocity error, m/s.
        disturbance_rate: per-step standard deviation of the disturbance's random walk, m/s^2
            (larger: faster and noisier; the default settles a step change in about 2 s).
        gate: innovations beyond this many standard deviations hold the disturbance.
        wall_gap: the disturbance is held while the ball's centre is closer than its radius plus
            this to a wall, m.
        radius: the ball's radius, m.
        geometry: the board (``maze.geometry.Geometry``), for the walls; None: no hold.
        filter_state: hand the controller the filter's position and velocity instead of the
            finite differences of the seen positions (:meth:`filtered`). Measured on the
            benchmark's serpentine: under 0.2 mm of camera noise (with ``velocity_noise=5e-3``)
            the tracking error falls from 4.1 to 2.1 mm RMS and the wall hits from 11 to 2, but
            after an extra 40 ms of dead time the error stays 1.6-2.1 x nominal instead of
            1.1-1.7 x; off by default.
    """

    def __init__(
        self,
        model: AxisModel,
        actuator: ActuatorParams,
        ball: BallParams | None = None,
        max_delay: int = 12,
        delay_memory_s: float = 0.5,
        delay_margin: float = 0.6,
        position_noise: float = 1e-4,
        velocity_noise: float = 1e-3,
        disturbance_rate: float = 0.003,
        gate: float = 5.0,
        wall_gap: float = 1e-3,
        radius: float = 0.00635,
        geometry=None,
        filter_state: bool = False,
    ) -> None:
        if int(max_delay) != max_delay or max_delay < 0:
            raise ValueError(f"max_delay must be an integer >= 0, got {max_delay!r}")
        for key, value in (("delay_memory_s", delay_memory_s), ("position_noise", position_noise),
                           ("velocity_noise", velocity_noise),
                           ("disturbance_rate", disturbance_rate), ("gate", gate)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{key} must be a finite number > 0, got {value!r}")
        if not 0 < delay_margin <= 1:
            raise ValueError(f"delay_margin must be in (0, 1], got {delay_margin!r}")
        self.model, self.actuator = model, actuator
        self.dt = float(model.dt)
        self.max_delay = int(max_delay)
        self.forget = math.exp(-self.dt / float(delay_memory_s))
        self.delay_margin = float(delay_margin)
        self.gate, self.wall_gap, self.radius = float(gate), float(wall_gap), float(radius)
        self.geometry = geometry
        self.filter_state = bool(filter_state)
        dt = self.dt
        self.ball_gain = G57 if ball is None else float(ball.gain)  # m/s^2 per sin(tilt)
        damp = 0.0 if ball is None else float(ball.damping)
        self.coupling = 0.0 if ball is None else float(ball.coupling)  # per rad/s^2
        self.rolling = 0.0 if ball is None else float(ball.rolling)  # m/s^2
        # The filter over (p, v, d) per axis: v' = (1 - c dt) v + dt (g sin(mean seen tilt)
        # + d), p' = p + dt v' (the order Bullet integrates in).
        a = 1.0 - damp * dt
        self._F = np.array([[1.0, dt * a, dt * dt], [0.0, a, dt], [0.0, 0.0, 1.0]])
        self._G = np.array([dt * dt, dt, 0.0])  # times g sin(tilt) of the step
        H = np.array([[1.0, 0.0, 0.0]])
        Q = np.diag([1e-12, float(velocity_noise) ** 2, float(disturbance_rate) ** 2])
        R = np.array([[float(position_noise) ** 2]])
        P = solve_discrete_are(self._F.T, H.T, Q, R)  # the prior covariance at steady state
        S = float((H @ P @ H.T)[0, 0] + R[0, 0])
        self._K = (P @ H.T / S)[:, 0]  # (3,) steady-state Kalman gain
        self._innov_sd = math.sqrt(S)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget everything: nominal model (no dead time, no disturbance)."""
        self.delay = 0
        self.disturbance = np.zeros(2)
        self._x: np.ndarray | None = None  # (2 axes, 3) filter state
        self._cost = np.zeros(self.max_delay + 1)
        self._commands: deque = deque(maxlen=self.max_delay + 2)
        self._prev: State | None = None
        self._sxy = self._syy = 0.0
        self.updates = 0
        self.held = 0

    @property
    def gain(self) -> float:
        """The ball's seen answer to the tilt over the model's (1: as modelled)."""
        return self._sxy / self._syy if self._syy > 1e-12 else 1.0

    @property
    def offset_deg(self) -> np.ndarray:
        """``(2,)`` the disturbance as the tilt offset of a mis-levelled base, degrees."""
        return np.degrees(self.disturbance / G57)

    @property
    def state(self) -> np.ndarray | None:
        """``(2, 2)`` the filter's position (m) and velocity (m/s) per axis, or None."""
        return None if self._x is None else self._x[:, :2].copy()

    def filtered(self, state: State) -> State:
        """``state`` with the filter's position and velocity (when ``filter_state``)."""
        if not self.filter_state or self._x is None:
            return state
        return dataclasses.replace(state, pos=self._x[:, 0].copy(), vel=self._x[:, 1].copy())

    def pending(self) -> np.ndarray:
        """``(delay, 2)`` the commands sent and not yet answered, oldest first, rad."""
        if self.delay == 0:
            return np.zeros((0, 2))
        past = list(self._commands)[-self.delay:]
        while len(past) < self.delay:
            past.insert(0, past[0] if past else np.zeros(2))
        return np.array(past)

    # ------------------------------------------------------------------ update
    def command_sent(self, u) -> None:
        """Record the command just sent, ``(2,)`` rad (call once per step, after acting)."""
        self._commands.append(np.asarray(u, dtype=np.float64).copy())

    def update(self, state: State) -> None:
        """Take in this step's seen state (``controllers.base.read_state``)."""
        prev = self._prev
        self._prev = state
        if prev is None or not self._commands:
            self._x = np.stack([np.array([state.pos[i], state.vel[i], 0.0]) for i in (0, 1)])
            return
        cmds = list(self._commands)
        self._update_delay(prev, state, cmds)
        self._update_disturbance(prev, state)
        self.updates += 1

    def _late(self, cmds: list, k: int) -> np.ndarray:
        """The command sent ``k`` steps before the last one (the oldest kept, if older)."""
        return cmds[max(len(cmds) - 1 - k, 0)]

    def _tilt_step(self, tilt: np.ndarray, rate: np.ndarray, u: np.ndarray, pos) -> np.ndarray:
        """The actuator's law for one step: ``(..., 2)`` tilts after it, rad."""
        lever = max(abs(float(pos[0])) + abs(float(pos[1])), 1e-3)
        return tilt + self.actuator.rate(u - tilt, rate, lever, self.dt) * self.dt

    def _update_delay(self, prev: State, now: State, cmds: list) -> None:
        n = self.max_delay + 1
        u = np.stack([self._late(cmds, k) for k in range(n)])  # (n, 2)
        pred = self._tilt_step(prev.tilt[None, :], prev.tilt_rate[None, :], u, prev.pos)
        err = ((pred - now.tilt[None, :]) ** 2).sum(axis=1)
        self._cost = self.forget * self._cost + err
        best = int(np.argmin(self._cost))
        floor = (1e-4) ** 2  # rad^2: below this every predictor is as good (no excitation)
        if best != self.delay and self._cost[best] < self.delay_margin * self._cost[self.delay] \
                and self._cost[self.delay] > floor:
            self.delay = best

    def _update_disturbance(self, prev: State, now: State) -> None:
        F, G, K = self._F, self._G, self._K
        x = self._x
        hold = self._near_wall(now.pos)
        # What the ball's model explains: the slope, the plate's turn (its angular acceleration
        # under the ball's centre, and the centrifugal pull of its rate: w^2 r - (w . r) w in
        # the plate, 5/7 of it for a rolling ball), the rolling resistance.
        w = 0.5 * (prev.tilt_rate + now.tilt_rate)  # (rate about y, minus rate about x)
        p = now.pos
        spin = np.array([w[0] * w[0] * p[0] + w[0] * w[1] * p[1],
                         w[1] * w[1] * p[1] + w[0] * w[1] * p[0]])
        drive = (self.ball_gain * np.sin(0.5 * (prev.tilt + now.tilt))
                 + self.coupling * (now.tilt_rate - prev.tilt_rate) / self.dt
                 + self.ball_gain / 9.81 * spin
                 - self.rolling * np.tanh(x[:, 1] / 0.005))  # (2,) m/s^2
        for i in (0, 1):
            xp = F @ x[i] + G * drive[i]
            innov = float(now.pos[i] - xp[0])
            if abs(innov) > self.gate * self._innov_sd:
                # An outlier (a bump, a hit): start again from what is seen, keep d.
                x[i] = np.array([now.pos[i], now.vel[i], x[i][2]])
                self.held += 1
                continue
            k = K.copy()
            if hold:
                k[2] = 0.0
            x[i] = xp + k * innov
        if hold:
            self.held += 1
        self.disturbance = x[:, 2].copy()
        # The gain: the seen acceleration over the modelled one, where the tilt drives it.
        acc = (now.vel - prev.vel) / self.dt - self.disturbance
        for i in (0, 1):
            if abs(prev.tilt[i]) > math.radians(1.0) and not hold:
                self._sxy = self.forget * self._sxy + acc[i] * drive[i]
                self._syy = self.forget * self._syy + drive[i] * drive[i]

    def _near_wall(self, pos) -> bool:
        g = self.geometry
        if g is None:
            return False
        return float(g.wall_distance(np.asarray(pos, dtype=float))) < self.radius + self.wall_gap
