"""A model-based controller that arrives slowly: LQR on an identified linear model.

The reference ends (sections 5.1.2 and 5.3) asking for a low-level controller that "takes care of
the direction of approach and goal achievement with a desired low-velocity profile": none of its
controllers plans the deceleration. Here each axis is modelled as

    x = (p, v, tilt),    x_{t+1} = A x_t + B u_t,    u = commanded tilt (rad)

with ``A, B`` identified by least squares from the same random-command samples the knn controller
clusters (:mod:`controllers.dynamics`); the state is estimated from the observation exactly as in
the samples. An infinite-horizon LQR (discrete Riccati equation) gives the gain; braking before the
target is part of its optimal policy. The position error is limited to ``max_speed * K_v / K_p`` so
that the ball cruises at no more than about ``max_speed`` on long hops and can stop in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_are

from controllers.base import Controller, Physics, read_state
from controllers.dynamics import SamplePlan, Samples, load_or_collect


@dataclass(frozen=True)
class AxisModel:
    """Linear per-axis model ``x' = A x + B u`` of ball and actuator.

    Attributes:
        A: ``(3, 3)`` state matrix over ``(p m, v m/s, tilt rad)``.
        B: ``(3, 1)`` input matrix (commanded tilt, rad).
        rmse: ``(3,)`` one-step prediction error on the samples, in state units.
        dt: control period, s.
    """

    A: np.ndarray
    B: np.ndarray
    rmse: np.ndarray
    dt: float = 0.01

    @property
    def acc_per_rad(self) -> float:
        """Steady-state ball acceleration per radian of command, m/s^2 per rad."""
        a, b = self.A, self.B[:, 0]
        tilt_gain = b[2] / (1.0 - a[2, 2])  # steady tilt per unit command
        return float((a[1, 2] * tilt_gain + b[1]) / self.dt)


def identify(samples: Samples) -> AxisModel:
    """Least-squares ``A, B`` from the samples' transitions (both axes pooled).

    Position enters only through ``p' = p + ...``: the dynamics do not depend on where the ball
    is, so ``p`` is not a regressor of the increments.
    """
    x, u, xn = samples.transitions()
    if len(x) < 10:
        raise ValueError(f"only {len(x)} usable transitions; sample more commands")
    reg = np.column_stack([x[:, 1], x[:, 2], u])  # (v, tilt, u)
    A, B, rmse = np.zeros((3, 3)), np.zeros((3, 1)), np.zeros(3)
    for row in range(3):
        y = xn[:, row] - (x[:, 0] if row == 0 else 0.0)
        coef, *_ = np.linalg.lstsq(reg, y, rcond=None)
        A[row, 1:], B[row, 0] = coef[:2], coef[2]
        rmse[row] = np.sqrt(np.mean((reg @ coef - y) ** 2))
    A[0, 0] = 1.0
    return AxisModel(A, B, rmse, samples.dt)


def lqr_gain(model: AxisModel, q: tuple[float, float, float], r: float) -> np.ndarray:
    """Infinite-horizon discrete LQR gain ``K`` (``(1, 3)``), ``u = -K x``.

    Args:
        model: the axis model.
        q: state weights ``(position 1/m^2, velocity s^2/m^2, tilt 1/rad^2)``.
        r: input weight, 1/rad^2.
    """
    Q, R = np.diag(np.asarray(q, dtype=float)), np.array([[float(r)]])
    P = solve_discrete_are(model.A, model.B, Q, R)
    return np.linalg.solve(R + model.B.T @ P @ model.B, model.B.T @ P @ model.A)


class MpcController(Controller):
    """LQR on the identified ball + actuator model, with a cruise-speed limit.

    Args:
        physics: the board's physics.
        q_pos: weight of the squared position error, 1/m^2.
        q_vel: weight of the squared velocity, s^2/m^2.
        q_tilt: weight of the squared tilt, 1/rad^2.
        r: weight of the squared command, 1/rad^2.
        max_speed: cruise speed on long hops, m/s (limits the position error the LQR sees).
        n_commands: random commands sampled for identification.
        seed: sampling seed.
        model: a ready model (then nothing is sampled).
    """

    name = "mpc"

    def __init__(
        self,
        physics: Physics,
        q_pos: float = 1.0,
        q_vel: float = 0.04,
        q_tilt: float = 0.0,
        r: float = 0.05,
        max_speed: float = 0.35,
        n_commands: int = 1500,
        seed: int = 0,
        model: AxisModel | None = None,
    ) -> None:
        super().__init__(physics)
        if q_pos <= 0 or q_vel < 0 or q_tilt < 0 or r <= 0 or max_speed <= 0:
            raise ValueError(f"need q_pos, r, max_speed > 0 and q_vel, q_tilt >= 0; got "
                             f"{q_pos}, {q_vel}, {q_tilt}, {r}, {max_speed}")
        if model is None:
            plan = SamplePlan(n_commands=int(n_commands), seed=int(seed))
            model = identify(load_or_collect(physics, plan))
        self.model = model
        self.K = lqr_gain(model, (q_pos, q_vel, q_tilt), r)[0]
        self.max_speed = float(max_speed)
        kp, kv = self.K[0], self.K[1]
        self.max_error = self.max_speed * kv / kp if kp > 0 else np.inf

    def act(self, obs: dict, target_xy) -> np.ndarray:
        state = read_state(obs["observation"], self.dt)
        error = self.target(target_xy) - state.pos
        norm = float(np.linalg.norm(error))
        if norm > self.max_error:
            error = error * (self.max_error / norm)
        # Per axis: x - x_ref = (-error, v, tilt); u = -K (x - x_ref).
        u = self.K[0] * error - self.K[1] * state.vel - self.K[2] * state.tilt
        return self.tilt_to_action(u)
