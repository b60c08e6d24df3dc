"""What every low-level controller shares: the interface, the physics it runs on, the state read
from an observation.

A controller turns an observation of the env (``maze.env``) and a target point into a tilt action
in ``[-1, 1]^2``. It sees only what the observation holds (reference, section 4.2.4): the last four
ball positions and board tilts. Velocity and acceleration are therefore estimated by finite
differences of the position history, as a controller on the real board would from camera frames.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np

from maze.numbers import plain
from maze.observation import HISTORY, ObsLayout

__all__ = ["HISTORY", "Controller", "Physics", "State", "read_state"]


@dataclass(frozen=True)
class Physics:
    """The physical parameters a model-based controller learns for: ball, actuator, timing.

    Build it with :meth:`of_env` (an env's board) or :meth:`default` (the default board's own
    defaults, read from ``maze.board.Board``: one source of truth).

    Attributes:
        ball: ball preset values (``maze.board.BallSpec`` fields: mass kg, radius m, ...).
        actuator: ``"pid"`` or ``"direct"`` (``maze.board.Board``).
        pid_gains: ``(kp, ki, kd)`` of the board's ``pid`` actuator.
        max_speed: joint speed limit, rad/s.
        max_torque: joint torque limit, N m.
        dt: control period, s.
        substeps: physics substeps per control period.
        max_angle: mechanical tilt limit, rad.
        max_tilt: tilt of a full-scale action, rad (the env's ``max_tilt``).
    """

    ball: tuple[tuple[str, float], ...]
    actuator: str
    pid_gains: tuple[float, float, float]
    max_speed: float
    max_torque: float
    dt: float
    substeps: int
    max_angle: float
    max_tilt: float

    @classmethod
    def of_env(cls, env) -> Physics:
        """The physics of a ``maze.env`` environment (wrapped or not)."""
        base = env.unwrapped
        b = base.board
        return cls(
            ball=tuple(sorted(dataclasses.asdict(b.ball).items())),
            actuator=b.actuator,
            pid_gains=tuple(float(g) for g in b.pid_gains),
            max_speed=float(b.max_speed),
            max_torque=float(b.max_torque),
            dt=float(b.dt),
            substeps=int(b.substeps),
            max_angle=float(b.max_angle),
            max_tilt=float(base.max_tilt),
        )

    @classmethod
    def default(cls, ball: str = "steel", **kwargs) -> Physics:
        """The default board's physics with a ball preset (no env needed).

        The values are read from the board itself (``maze.board.Board``: its
        ``DEFAULT_PID_GAINS`` and the defaults of its constructor) and the env's default
        full-scale tilt, so they cannot drift from what a default run uses.

        Args:
            ball: a ball preset name (``maze.board.BALLS``).
            **kwargs: fields to set otherwise (e.g. ``actuator="direct"``).
        """
        from maze.board import BALLS

        if ball not in BALLS:
            raise ValueError(f"unknown ball preset {ball!r}; known: {', '.join(BALLS)}")
        fields = {**board_defaults(), **kwargs}
        return cls(ball=tuple(sorted(dataclasses.asdict(BALLS[ball]).items())), **fields)

    @property
    def ball_dict(self) -> dict[str, float]:
        return dict(self.ball)

    @property
    def radius(self) -> float:
        """Ball radius, m."""
        return float(self.ball_dict["radius"])

    def board_kwargs(self) -> dict:
        """Keyword arguments that build a ``maze.board.Board`` with these physics."""
        from maze.board import BallSpec

        return {
            "ball": BallSpec(**self.ball_dict), "actuator": self.actuator,
            "pid_gains": self.pid_gains, "max_speed": self.max_speed,
            "max_torque": self.max_torque, "dt": self.dt, "substeps": self.substeps,
            "max_angle_deg": math.degrees(self.max_angle),
        }

    def key(self, **extra) -> str:
        """A short hash of the physics that shape the ball's response (not ``max_tilt``), plus
        ``extra`` values (e.g. the sampling plan)."""
        fields = dataclasses.asdict(self)
        fields.pop("max_tilt")
        fields["ball"] = dict(self.ball)
        fields.update(extra)
        text = json.dumps(fields, sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def board_defaults() -> dict:
    """The :class:`Physics` fields of the default board: ``maze.board.Board``'s constructor
    defaults and ``DEFAULT_PID_GAINS``, and the env's default ``max_tilt_deg``."""
    import inspect

    from maze.board import Board

    params = inspect.signature(Board.__init__).parameters
    out = {
        "actuator": params["actuator"].default,
        "pid_gains": tuple(float(g) for g in Board.DEFAULT_PID_GAINS),
        "max_speed": float(params["max_speed"].default),
        "max_torque": float(params["max_torque"].default),
        "dt": float(params["dt"].default),
        "substeps": int(params["substeps"].default),
        "max_angle": math.radians(float(params["max_angle_deg"].default)),
    }
    from maze.env import LabyrinthEnv

    tilt = inspect.signature(LabyrinthEnv.__init__).parameters["max_tilt_deg"].default
    out["max_tilt"] = math.radians(float(tilt))
    return out


@dataclass(frozen=True)
class State:
    """The ball and board state read from one observation vector.

    Attributes:
        pos: ``(2,)`` ball centre, m.
        vel: ``(2,)`` ball velocity, m/s (second-order backward difference of positions).
        acc: ``(2,)`` ball acceleration, m/s^2 (second difference; lags one step).
        tilt: ``(2,)`` board tilt, rad.
        tilt_rate: ``(2,)`` board tilt rate, rad/s (backward difference).
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray


def read_state(observation: np.ndarray, dt: float, layout: ObsLayout | None = None) -> State:
    """Estimate the state from an env observation vector (``obs["observation"]``).

    Args:
        observation: the env's observation vector: positions and tilts, oldest first, then
            any extra blocks (``layout``).
        dt: time between observations, s.
        layout: the env's observation layout (``env.unwrapped.obs_layout``); None: the default
            history of 4.
    """
    lay = layout if layout is not None else ObsLayout(HISTORY, dt)
    if lay.history < 3:
        raise ValueError(f"a state estimate needs a history of at least 3 positions, the "
                         f"observation keeps {lay.history}")
    v = np.asarray(observation, dtype=np.float64).reshape(-1)
    if v.shape[0] < lay.core:
        raise ValueError(f"observation has {v.shape[0]} entries, expected at least {lay.core}")
    p = lay.positions(v)
    t = lay.tilts(v)
    # (3 p_t - 4 p_{t-1} + p_{t-2}) / 2dt is exact for constant acceleration: no half-step lag.
    vel = (3.0 * p[-1] - 4.0 * p[-2] + p[-3]) / (2.0 * dt)
    acc = (p[-1] - 2.0 * p[-2] + p[-3]) / dt**2
    return State(pos=p[-1], vel=vel, acc=acc, tilt=t[-1], tilt_rate=(t[-1] - t[-2]) / dt)


class Controller:
    """Base of the low-level controllers: ``reset(obs)`` then ``act(obs, target_xy)`` each step.

    Args:
        physics: the physics the controller acts on (dt and the action's full-scale tilt).
    """

    name = "base"

    def __init__(self, physics: Physics) -> None:
        self.physics = physics
        self.dt = physics.dt
        self.max_tilt = physics.max_tilt

    def reset(self, obs: dict) -> None:
        """Start of an episode (or after the ball was moved): forget internal state."""

    def act(self, obs: dict, target_xy) -> np.ndarray:
        """The action ``(2,)`` float32 in ``[-1, 1]`` that heads for ``target_xy`` (m)."""
        raise NotImplementedError

    def tilt_to_action(self, tilt) -> np.ndarray:
        """A commanded tilt ``(2,)`` in rad as an action in ``[-1, 1]``."""
        return np.clip(np.asarray(tilt, dtype=np.float64) / self.max_tilt, -1.0, 1.0).astype(
            np.float32
        )

    @staticmethod
    def target(target_xy) -> np.ndarray:
        t = np.asarray(target_xy, dtype=np.float64).reshape(-1)
        if t.shape != (2,) or not np.isfinite(t).all():
            raise ValueError(
                f"target_xy must be a finite (x, y) point in metres, got {plain(target_xy)}")
        return t
