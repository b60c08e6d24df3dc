"""The tilting board and its ball in PyBullet: the one owner of the physics client.

:class:`Board` keeps the client, the step and the state. What it is made of lives beside it:
the balls (:mod:`maze.balls`), the actuator (:mod:`maze.actuator`), the bodies built from the
board's geometry (:mod:`maze.bodies`), the contact and hole rules (:mod:`maze.contacts`), the
frames (:mod:`maze.kinematics`) and the camera (:mod:`maze.camera`).

The board is a fixed-base gimbal of two revolute joints driven by motors, so its motion reaches
the ball through the contacts (PHYSICS.md: a teleported board does not launch the ball, a jointed
one does). Walls and the frame are the board's own rectangles (:attr:`maze.layout.Maze.geometry`),
whatever resolution a grid layout was drawn at.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from functools import partial

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from maze.actuator import DEFAULT_MAX_LIFT_SPEED, DEFAULT_PID_GAINS, GRAVITY, KINDS, PidActuator
from maze.balls import BALLS, BallSpec, ball_spec, sphere_mass
from maze.bodies import (
    WALL_LINK,
    X_JOINT,
    Y_JOINT,
    build_ball,
    build_board,
    build_goal_marker,
)
from maze.camera import CameraConfig, OverheadCamera, PerspectiveCamera
from maze.contacts import BoardEvents, HoleRule, WallContacts, off_board
from maze.geometry import LayoutError, merge_cells
from maze.kinematics import board_to_world, velocity_on_board, world_to_board
from maze.layout import Maze
from maze.numbers import plain

logger = logging.getLogger(__name__)

__all__ = ["BALLS", "BallSpec", "Board", "BoardEvents", "sphere_mass", "wall_rectangles"]

_JOINTS = (X_JOINT, Y_JOINT)
DEFAULT_GOAL_RADIUS = 0.01  # m: the goal pad (the env's default success radius)


def wall_rectangles(walls: np.ndarray) -> np.ndarray:
    """Merged wall cells of a grid, ``(K, 4)`` int ``(r0, c0, r1, c1)`` (see
    :func:`maze.geometry.merge_cells`)."""
    return merge_cells(walls)


class _BoundCalls:
    """The pybullet functions used every step, bound to one client id."""

    _NAMES = ("stepSimulation", "getJointStates", "getBasePositionAndOrientation",
              "getBaseVelocity", "getContactPoints", "setJointMotorControlArray",
              "applyExternalForce", "resetBasePositionAndOrientation", "resetBaseVelocity")

    def __init__(self, client: BulletClient) -> None:
        cid = client._client
        for name in self._NAMES:
            setattr(self, name, partial(getattr(p, name), physicsClientId=cid))


@contextlib.contextmanager
def _quiet_stdout():
    """Silence what PyBullet's C code prints on connect (``argv[0]=`` lines)."""
    try:
        fd = os.dup(1)
    except OSError:  # no real stdout (an embedded interpreter)
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def has_display() -> bool:
    """Whether a GUI window can open (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Board:
    """A tilting labyrinth board with one ball, in its own PyBullet client.

    Args:
        maze: the layout or metric board (its :attr:`~maze.layout.Maze.geometry` is built).
        ball: a preset name from :data:`BALLS` or a :class:`BallSpec`.
        actuator: ``"pid"`` (a PID per axis whose output is the joint's target rate, reference
            section 3.1) or ``"direct"`` (the joint motor's own position servo); see
            :mod:`maze.actuator`.
        max_angle_deg: mechanical tilt limit per axis (joint limits and command clipping), deg.
        pid_gains: ``(kp, ki, kd)`` of the ``pid`` actuator; None for
            :data:`maze.actuator.DEFAULT_PID_GAINS`.
        max_speed: joint speed limit, rad/s.
        max_torque: joint motor torque limit, N m.
        dt: control period (one :meth:`step`), s.
        substeps: physics substeps per control period (``dt / substeps`` is Bullet's step).
        wall_height: m.
        gui: open the PyBullet GUI and pace :meth:`step` to real time (needs a display).
        goal_radius: distance from the goal pad centre that counts as on the goal, m.
        max_lift_speed: ``pid`` only: largest speed, normal to the plate, of the plate under the
            ball, m/s; None for no limit.
        max_lift_accel: ``pid`` only: largest acceleration of the plate under the ball, m/s^2.
        camera: None for the straight-down picture (:class:`maze.camera.OverheadCamera`), or a
            :class:`maze.camera.CameraConfig` (or a dict of its fields) for a perspective camera
            with lighting, lens, noise and timing (:class:`maze.camera.PerspectiveCamera`);
            :meth:`camera_image` and ``env.render()`` use it.

    Raises:
        ValueError: a bad argument, naming it.
        RuntimeError: ``gui=True`` without a display.
    """

    DEFAULT_PID_GAINS = DEFAULT_PID_GAINS

    def __init__(
        self,
        maze: Maze,
        ball: str | BallSpec = "steel",
        actuator: str = "pid",
        max_angle_deg: float = 10.0,
        pid_gains: tuple[float, float, float] | None = None,
        max_speed: float = 2.0,
        max_torque: float = 5.0,
        dt: float = 0.01,
        substeps: int = 4,
        wall_height: float = 0.012,
        gui: bool = False,
        goal_radius: float = DEFAULT_GOAL_RADIUS,
        max_lift_speed: float | None = DEFAULT_MAX_LIFT_SPEED,
        max_lift_accel: float = GRAVITY,
        camera: CameraConfig | dict | None = None,
    ) -> None:
        self.client: BulletClient | None = None
        if not isinstance(maze, Maze):
            raise ValueError(f"maze must be a maze.Maze, got {type(maze).__name__}")
        ball = ball_spec(ball)
        if actuator not in KINDS:
            raise ValueError(f"unknown actuator {actuator!r}; known: {', '.join(KINDS)}")
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
            raise ValueError(f"substeps must be a positive int, got {substeps!r}")
        for name, value in (("dt", dt), ("max_angle_deg", max_angle_deg),
                            ("max_speed", max_speed), ("max_torque", max_torque),
                            ("wall_height", wall_height), ("goal_radius", goal_radius),
                            ("max_lift_accel", max_lift_accel)):
            if isinstance(value, bool) or not isinstance(value, int | float | np.number) or not (
                    math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {plain(value)}")
        if max_angle_deg > 45:
            raise ValueError(f"max_angle_deg must be at most 45, got {max_angle_deg!r}")
        if max_lift_speed is not None and not (math.isfinite(max_lift_speed)
                                               and max_lift_speed > 0):
            raise ValueError(f"max_lift_speed must be positive or None, got {max_lift_speed!r}")
        gains = DEFAULT_PID_GAINS if pid_gains is None else tuple(map(float, pid_gains))
        if len(gains) != 3 or not all(math.isfinite(g) for g in gains):
            raise ValueError(f"pid_gains must be three finite numbers (kp, ki, kd): {pid_gains}")
        if gui and not has_display():
            raise RuntimeError("the PyBullet GUI needs a display, and neither DISPLAY nor "
                               "WAYLAND_DISPLAY is set; use render_mode='rgb_array' (frames) or "
                               "run under a display (e.g. xvfb-run)")
        self.maze, self.ball, self.actuator = maze, ball, actuator
        self.geometry = maze.geometry
        self.max_angle = math.radians(max_angle_deg)
        self.pid_gains, self.max_speed, self.max_torque = gains, float(max_speed), float(max_torque)
        self.substeps, self.wall_height, self.gui = int(substeps), float(wall_height), bool(gui)
        self._dt = float(dt)
        self.max_lift_speed = None if max_lift_speed is None else float(max_lift_speed)
        self.max_lift_accel = float(max_lift_accel)
        self.goal_radius = float(goal_radius)
        self._pid = PidActuator(gains, self._dt, self.max_speed, self.max_lift_speed,
                                self.max_lift_accel)

        with _quiet_stdout():
            self.client = BulletClient(connection_mode=p.GUI if gui else p.DIRECT)
        c = self.client
        c.setGravity(0.0, 0.0, -GRAVITY)
        c.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=self.substeps)
        # The per-step calls skip BulletClient's attribute lookup (a measurable cost per call).
        self._fast = _BoundCalls(c)
        body = build_board(c, self.geometry, self.max_angle, self.wall_height)
        self.board_id = body.body_id
        self._boxes = body.boxes
        self.ball_id = build_ball(
            c, ball.radius, ball.mass, ball.lateral_friction, ball.rolling_friction,
            ball.spinning_friction, ball.restitution, ball.linear_damping, ball.angular_damping,
            ball.inertia_factor)
        self._goal_id = build_goal_marker(c, self.goal_radius)
        config = CameraConfig.of(camera)
        self.camera = (OverheadCamera(self.geometry.size) if config is None
                       else PerspectiveCamera(self.geometry.size, config, self.wall_height))
        self._walls = WallContacts(self._boxes, WALL_LINK, ball.mass, self._dt)
        self._holes = HoleRule(self.geometry, ball.radius)
        self._vel_world = (0.0, 0.0, 0.0)
        self._forces = (self.max_torque, self.max_torque)
        self._captured = None
        self.reset(self.rest_point())

    # ------------------------------------------------------------------ properties
    @property
    def dt(self) -> float:
        """Control period, s (one :meth:`step`)."""
        return self._dt

    @property
    def wall_boxes(self) -> np.ndarray:
        """``(K, 4)`` wall boxes ``(cx, cy, half_x, half_y)`` in the board frame, m (the board's
        walls, then the four boxes of its frame)."""
        return self._boxes.copy()

    @property
    def command(self) -> np.ndarray:
        """``(2,)`` current target tilt, rad."""
        return np.array(self._command)

    def rest_point(self) -> np.ndarray:
        """A place for the ball at rest: the layout's start, or the nearest point to it (or to
        the board's centre) where the ball fits."""
        r = self.ball.radius
        start = self.maze.start_xy
        for target in ([start] if start is not None else []) + [np.zeros(2)]:
            p_ = self.geometry.nearest_fit(target, r + 1e-6)
            if p_ is not None:
                return p_
        raise LayoutError(f"layout {self.maze.name!r} has no place where a ball of radius "
                          f"{r * 1000:.2f} mm fits")

    # ------------------------------------------------------------------ episode
    def reset(self, ball_xy, tilt=(0.0, 0.0), goal_xy=None) -> None:
        """Put the ball at rest on the plate and the board at rest at a tilt.

        Args:
            ball_xy: ``(2,)`` ball centre in the board frame, m; the ball must fit there (off
                every hole, its radius clear of every wall).
            tilt: ``(2,)`` board tilt, rad (clipped to the mechanical limit); also the command.
            goal_xy: ``(2,)`` goal pad centre in the board frame, m, or None for no goal.

        Raises:
            ValueError: a position off the board, over a hole, or where the ball overlaps a wall.
        """
        if self.client is None:
            raise RuntimeError("the board is closed")
        xy = self._check_xy(ball_xy, "ball_xy")
        g = self.geometry
        problem = None
        if not bool(g.contains(xy)):
            problem = "is outside the playing area"
        elif int(g.hole_at(xy)) >= 0:
            problem = "is over a hole"
        else:
            d = float(g.wall_distance(xy))
            if d <= 0:
                problem = "is on a wall"
            elif d < self.ball.radius - 1e-9:
                problem = (f"overlaps a wall ({d * 1000:.2f} mm from it, the ball's radius is "
                           f"{self.ball.radius * 1000:.2f} mm)")
        if problem is not None:
            raise ValueError(f"ball_xy ({xy[0]:.4f}, {xy[1]:.4f}) m {problem} on layout "
                             f"{self.maze.name!r}")
        self._goal = None if goal_xy is None else self._check_xy(goal_xy, "goal_xy")
        self._command = self._clip_tilt(tilt, "tilt")
        c = self.client
        qx, qy = -self._command[1], self._command[0]
        c.resetJointState(self.board_id, X_JOINT, qx, 0.0)
        c.resetJointState(self.board_id, Y_JOINT, qy, 0.0)
        pos = board_to_world(qx, qy, (xy[0], xy[1], self.ball.radius))
        c.resetBasePositionAndOrientation(self.ball_id, pos, [0, 0, 0, 1])
        c.resetBaseVelocity(self.ball_id, [0, 0, 0], [0, 0, 0])
        self._set_captured(None)
        self._pid.reset()
        self._fell = False
        self._walls.reset()
        self._last_wall = time.perf_counter()
        self._apply_motors()
        self._read_state()

    def set_command(self, tilt) -> None:
        """Set the target tilt ``(2,)`` in rad, clipped to +-max_angle.

        Raises:
            ValueError: a NaN or non-finite command, or not two numbers.
        """
        self._command = self._clip_tilt(tilt, "command")
        if self.actuator == "direct":  # the pid actuator reads the command in step()
            self._apply_motors()

    def step(self) -> BoardEvents:
        """Advance one control period: actuator, drag, one ``stepSimulation``, events.

        The balloon's air drag is computed from the velocity at the start of the step and held
        over its substeps (applied at the control rate).

        Returns:
            What happened during the step.
        """
        if self.client is None:
            raise RuntimeError("the board is closed")
        fast = self._fast
        if self.actuator == "pid":
            ux, uy = self._pid.step(self._command, self._tilt, self._tilt_rate, self._pos_board,
                                    lever_limit=self._captured is None)
            fast.setJointMotorControlArray(self.board_id, _JOINTS, p.VELOCITY_CONTROL,
                                           targetVelocities=(-uy, ux), forces=self._forces)
        if self.ball.drag > 0 and self._captured is None:
            vx, vy, vz = self._vel_world
            k = -self.ball.drag * math.sqrt(vx * vx + vy * vy + vz * vz)
            # Applied once per control step and held over its substeps (Bullet clears it).
            fast.applyExternalForce(self.ball_id, -1, (k * vx, k * vy, k * vz), self._pos_world,
                                    p.WORLD_FRAME)
        vel_before = self._vel_world
        fast.stepSimulation()
        if self.gui:
            lag = self._dt - (time.perf_counter() - self._last_wall)
            if lag > 0:
                time.sleep(lag)
            self._last_wall = time.perf_counter()
        self._read_state()
        return self._events(vel_before)

    # ------------------------------------------------------------------ readings
    def ball_position(self) -> np.ndarray:
        """``(2,)`` ball centre in the board frame, m."""
        return np.array(self._pos_board[:2])

    def ball_height(self) -> float:
        """Ball centre height above the plate surface, m (negative once in a hole)."""
        return float(self._pos_board[2])

    def ball_velocity(self) -> np.ndarray:
        """``(2,)`` ball velocity relative to the board, in the board frame, m/s."""
        return velocity_on_board(self._tilt, self._tilt_rate, self._pos_world, self._vel_world)

    def tilt(self) -> np.ndarray:
        """``(2,)`` actual tilt, rad."""
        return np.array(self._tilt)

    def tilt_velocity(self) -> np.ndarray:
        """``(2,)`` tilt rate, rad/s."""
        return np.array(self._tilt_rate)

    # ------------------------------------------------------------------ state
    def save_state(self) -> dict:
        """A snapshot of the simulation and the actuator; see :meth:`restore_state`."""
        return {"bullet": self.client.saveState(), "command": self._command,
                "pid": self._pid.state(), "fell": self._fell, "captured": self._captured,
                "contacts": self._walls.touching, "goal": self._goal}

    def restore_state(self, state: dict) -> None:
        """Return exactly to a snapshot from :meth:`save_state` of this board."""
        self.client.restoreState(stateId=state["bullet"])
        self._command = state["command"]
        self._pid.restore(state["pid"])
        self._fell, self._goal = state["fell"], state["goal"]
        self._walls.touching = state["contacts"]
        self._set_captured(state["captured"])
        self._apply_motors()
        self._read_state()

    # ------------------------------------------------------------------ pictures
    def camera_image(self, width: int | None = None, height: int | None = None,
                     camera=None) -> np.ndarray:
        """The board as its camera sees it now (TinyRenderer): ``(height, width, 3)`` uint8 RGB.

        Args:
            width: pixels; None for the camera's own (128 for the straight-down picture).
            height: pixels; None for the camera's own.
            camera: a camera of :mod:`maze.camera` to look through instead of the board's own.

        Raises:
            ValueError: a size that is not a whole number of pixels in [1, 4096].
        """
        if self.client is None:
            raise RuntimeError("the board is closed")
        self._place_goal_marker()
        return (self.camera if camera is None else camera).image(self.client, width, height)

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if getattr(self, "client", None) is not None:
            try:
                self.client.disconnect()
            except p.error:
                pass
            self.client = None

    def __enter__(self) -> Board:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    # ------------------------------------------------------------------ internals
    def _check_xy(self, xy, what: str) -> np.ndarray:
        try:
            arr = np.asarray(xy, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{what} must be two numbers (x, y) in metres, got {xy!r}") from None
        if arr.shape != (2,) or not np.isfinite(arr).all():
            raise ValueError(f"{what} must be two finite numbers (x, y) in metres, got {xy!r}")
        return arr

    def _clip_tilt(self, tilt, what: str) -> tuple[float, float]:
        try:
            arr = np.asarray(tilt, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{what} must be two tilt angles in radians, got {tilt!r}") from None
        if arr.shape != (2,) or not np.isfinite(arr).all():
            raise ValueError(f"{what} must be two finite tilt angles in radians, got {tilt!r}")
        return tuple(np.clip(arr, -self.max_angle, self.max_angle).tolist())

    def _apply_motors(self) -> None:
        """Hand the motors their current targets (after a reset, restore or new command).

        ``direct``: the joint's position servo with speed and torque limits; ``pid``: the last
        target rates, so that even bare ``stepSimulation`` calls continue the same motion.
        """
        if self.actuator == "pid":
            ux, uy = self._pid.rates
            self._fast.setJointMotorControlArray(self.board_id, _JOINTS, p.VELOCITY_CONTROL,
                                                 targetVelocities=(-uy, ux), forces=self._forces)
            return
        for joint, target in ((X_JOINT, -self._command[1]), (Y_JOINT, self._command[0])):
            self.client.setJointMotorControl2(
                self.board_id, joint, p.POSITION_CONTROL, targetPosition=target,
                force=self.max_torque, maxVelocity=self.max_speed, positionGain=1.0)

    def _read_state(self) -> None:
        """Cache joint states and the ball pose after a step (one call each)."""
        c = self._fast
        (qx, wx, *_), (qy, wy, *_) = c.getJointStates(self.board_id, _JOINTS)
        self._tilt = (qy, -qx)
        self._tilt_rate = (wy, -wx)
        if self._captured is not None:  # held in its hole, below the plate, moving with it
            hx, hy = self._captured
            pos = board_to_world(qx, qy, (hx, hy, -self.ball.radius))
            c.resetBasePositionAndOrientation(self.ball_id, pos, [0, 0, 0, 1])
            c.resetBaseVelocity(self.ball_id, [0, 0, 0], [0, 0, 0])
        self._pos_world = c.getBasePositionAndOrientation(self.ball_id)[0]
        self._vel_world = c.getBaseVelocity(self.ball_id)[0]
        self._pos_board = world_to_board(qx, qy, self._pos_world)

    def _set_captured(self, hole_xy) -> None:
        """Hold the ball in a hole (no contact with the board) or release it (None)."""
        was = self._captured
        self._captured = hole_xy
        if (was is None) != (hole_xy is None):
            enable = int(hole_xy is None)
            for link in range(-1, self.client.getNumJoints(self.board_id)):
                self.client.setCollisionFilterPair(self.ball_id, self.board_id, -1, link, enable)

    def _events(self, vel_before: tuple[float, float, float]) -> BoardEvents:
        x, y, z = self._pos_board
        ev = BoardEvents()
        ev.new_contacts, ev.impulse = self._walls.judge(
            self._fast.getContactPoints(self.ball_id, self.board_id), vel_before,
            self._vel_world, self._tilt)
        if self._captured is None and not self._fell:
            if off_board(self.geometry, x, y, z):
                self._fell = True
            elif self._holes.any:
                hole = self._holes.capture(x, y, z)
                if hole is not None:
                    self._set_captured(hole)
                    self._read_state()
        ev.fell, ev.in_hole = self._fell, self._captured is not None
        if self._goal is not None and self._captured is None and not self._fell:
            ev.on_goal = (x - self._goal[0]) ** 2 + (y - self._goal[1]) ** 2 <= self.goal_radius**2
        if self.gui:
            self._place_goal_marker()
        return ev

    def _place_goal_marker(self) -> None:
        qx, qy = -self._tilt[1], self._tilt[0]
        if self._goal is None:
            pos, orn = [0, 0, -1], [0, 0, 0, 1]
        else:
            pos = board_to_world(qx, qy, (self._goal[0], self._goal[1], 1e-4))
            orn = self.client.getQuaternionFromEuler([qx, 0, 0])
            orn = self.client.multiplyTransforms([0, 0, 0], orn, [0, 0, 0],
                                                 self.client.getQuaternionFromEuler([0, qy, 0]))[1]
        self.client.resetBasePositionAndOrientation(self._goal_id, pos, orn)
