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
