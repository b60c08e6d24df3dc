"""The board's actuator: how the motors follow an absolute tilt command.

Two kinds (reference, section 3.1):

- ``pid`` (the default): a PID per axis on the tilt error, run every control step, whose output is
  the joint's target rate. The velocity-driven joint integrates that output, so proportional action
  alone has no steady-state error. The output is limited physically, as the reference clips its
  PID by the ball's distance from the centre: turning about y at rate ``u`` moves the plate under
  a ball at ``x`` normal to the plate at ``u * x``, so each axis keeps to ``max_lift_speed / L``
  (``L = |x| + |y|``) and changes its rate by at most ``max_lift_accel / L`` per second, braking
  in time. Without that, a bang-bang policy throws the ball over the walls of a large board.
- ``direct``: the joint motor's own position servo at its speed and torque limits (fast; a quick
  swing throws the ball, PHYSICS.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from maze.constants import GRAVITY

KINDS = ("pid", "direct")

# kp = 50 /s halves the error every 10 ms step without overshoot: 5 degrees settle to 2 % in
# 70-90 ms, 140 ms with the ball in a corner of a 25x25-cell board. An integral term only adds
# overshoot here, and a rate term only rescales kp.
DEFAULT_PID_GAINS = (50.0, 0.0, 0.0)
DEFAULT_MAX_LIFT_SPEED = 0.3  # m/s: throws the ball at most 0.3^2 / (2 g) = 4.6 mm high


@dataclass
class PidActuator:
    """The ``pid`` actuator's law and state (integral, last rates).

    Args:
        gains: ``(kp, ki, kd)`` in (rad/s)/rad, (rad/s)/(rad s), (rad/s)/(rad/s).
        dt: control period, s.
        max_speed: joint speed limit, rad/s.
        max_lift_speed: largest speed normal to the plate of the plate under the ball, m/s;
            None for no limit.
        max_lift_accel: largest acceleration of the plate under the ball, normal to it, m/s^2.
    """

    gains: tuple[float, float, float]
    dt: float
    max_speed: float
    max_lift_speed: float | None = DEFAULT_MAX_LIFT_SPEED
    max_lift_accel: float = GRAVITY

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the integral and the last rates."""
        self.integral = [0.0, 0.0]
        self.rates = (0.0, 0.0)

    def state(self) -> tuple[list[float], tuple[float, float]]:
        """What :meth:`restore` needs to continue exactly."""
        return list(self.integral), self.rates

    def restore(self, state) -> None:
        integral, rates = state
        self.integral, self.rates = list(integral), tuple(rates)

    def step(self, command, tilt, tilt_rate, ball_xy, lever_limit: bool = True
             ) -> tuple[float, float]:
        """Target tilt rates ``(ux, uy)`` in rad/s for this control step.

        Args:
            command: ``(2,)`` commanded tilt, rad.
            tilt: ``(2,)`` measured tilt, rad.
            tilt_rate: ``(2,)`` measured tilt rate, rad/s.
            ball_xy: ``(2,)`` ball centre in the board frame, m (for the lift limit).
            lever_limit: apply the lift limit (off while the ball is held in a hole).
        """
        kp, ki, kd = self.gains
        dt, vmax = self.dt, self.max_speed
        amax = math.inf
        if self.max_lift_speed is not None and lever_limit:
            lever = max(abs(ball_xy[0]) + abs(ball_xy[1]), 1e-3)
            vmax = min(vmax, self.max_lift_speed / lever)
            amax = self.max_lift_accel / lever
        out = []
        for i in (0, 1):
            err = command[i] - tilt[i]
            # Anti-windup: the integral term alone never asks for more than the speed limit.
            lim = self.max_speed / ki if ki > 0 else 0.0
            self.integral[i] = min(max(self.integral[i] + err * dt, -lim), lim)
            # Derivative on the measured rate, so a command jump gives no kick.
            u = kp * err + ki * self.integral[i] - kd * tilt_rate[i]
            brake = math.sqrt(2.0 * amax * abs(err)) if amax < math.inf else vmax
            u = min(max(u, -min(vmax, brake)), min(vmax, brake))
            rate = tilt_rate[i]
            out.append(min(max(u, rate - amax * dt), rate + amax * dt))
        self.rates = (out[0], out[1])
        return self.rates


class CommandPath:
    """What happens to a tilt command before the motors see it: dead time, then play.

    A perturbation of the nominal actuator (:mod:`maze.perturb`). The dead time holds the
    commands of the last ``delay / dt`` steps and hands on the one given ``delay`` ago (a
    fraction of a step is a linear blend of the two neighbouring commands). The play (backlash)
    is the classic play operator between the servo and the plate: the plate's target follows
    the command only once the command has crossed a dead band of ``backlash`` radians, so after
    a reversal the command must move that far before the plate moves at all, and at rest the
    plate sits up to ``backlash / 2`` short of the command, on the side it came from.

    Args:
        dt: control period, s.
        delay: dead time, s (>= 0).
        backlash: dead band width, rad (>= 0).
    """

    def __init__(self, dt: float, delay: float = 0.0, backlash: float = 0.0) -> None:
        if not (math.isfinite(delay) and delay >= 0 and math.isfinite(backlash)
                and backlash >= 0):
            raise ValueError(f"delay and backlash must be finite and >= 0, got {delay!r}, "
                             f"{backlash!r}")
        self.dt, self.delay, self.backlash = float(dt), float(delay), float(backlash)
        self._steps = self.delay / self.dt
        self._queue: list[tuple[float, float]] = []
        self._out = (0.0, 0.0)

    def reset(self, command) -> None:
        """Forget the past: the board has rested at ``command`` (rad) for long."""
        c = (float(command[0]), float(command[1]))
        self._queue = [c] * (int(math.ceil(self._steps)) + 1)
        self._out = c

    def state(self) -> tuple[list, tuple[float, float]]:
        """What :meth:`restore` needs to continue exactly."""
        return list(self._queue), self._out

    def restore(self, state) -> None:
        queue, out = state
        self._queue, self._out = list(queue), tuple(out)

    def __call__(self, command) -> tuple[float, float]:
        """The plate's target this step for the newest ``command`` ``(2,)``, rad."""
        q = self._queue
        q.append((float(command[0]), float(command[1])))
        n = int(math.ceil(self._steps))
        del q[: len(q) - n - 1]
        frac = n - self._steps  # share of the newer neighbour
        old, new = q[0], q[1] if n >= 1 else q[0]
        late = (old[0] + frac * (new[0] - old[0]), old[1] + frac * (new[1] - old[1]))
        if self.backlash <= 0:
            self._out = late
            return late
        half = self.backlash / 2.0
        out = tuple(min(max(o, c - half), c + half) for o, c in zip(self._out, late, strict=True))
        self._out = (out[0], out[1])
        return self._out
