"""The tilting board and its ball in PyBullet: the one owner of the physics client.

The board is a fixed-base multibody gimbal (reference, section 3.1 "Base-Board"): a base, a link
turning about the world x axis, and a link turning about its own y axis that carries the plate.
The walls hang on further links fixed to the plate. Both revolute joints are driven by motors,
so the board's motion reaches the ball through the contacts (PHYSICS.md: a teleported board does
not launch the ball, a jointed one does).

Tilt convention (ARCHITECTURE.md): ``tilt[0] > 0`` lets gravity accelerate the ball towards
``+x`` of the board, ``tilt[1] > 0`` towards ``+y``. A positive turn about ``+y`` lowers the
``+x`` edge, a positive turn about ``+x`` raises the ``+y`` edge, so
``tilt = (q_y, -q_x)`` for joint angles ``q_x`` (outer joint) and ``q_y`` (inner joint).

The ``pid`` actuator (the default) limits how fast the plate under the ball may move normal to
the plate, as the reference clips its PID by the ball's distance from the centre; without that,
a bang-bang policy throws the ball over the 12 mm walls of a large board. The ``direct``
actuator is the raw position servo: a fast swing throws the ball (PHYSICS.md).

Holes are a rule, not geometry: when the ball centre passes within :attr:`Board.hole_radius`
of a hole's centre the ball is captured (held in the hole, out of reach of the plate and
walls), as a real ball drops once its centre is over the rim.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from functools import partial

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from maze.layout import Maze

logger = logging.getLogger(__name__)

GRAVITY = 9.81  # m/s^2
WOOD_DENSITY = 700.0  # kg/m^3, plate and walls
PLATE_THICKNESS = 0.006  # m
# createCollisionShapeArray / createVisualShapeArray keep only their first 16 shapes and drop
# the rest without a word: the reason a compound of 30 boxes "lets the ball through" walls.
SHAPES_PER_LINK = 16
_X_JOINT, _Y_JOINT, _PLATE = 0, 1, 1  # joint and link indices; hole and wall links follow
_JOINTS = (_X_JOINT, _Y_JOINT)
_CONTACT_TOL = 1e-4  # m: a manifold point closer than this counts as touching
_CONTACT_NEAR = 1e-3  # m: a point this close counts if the ball's momentum shows a push


class _BoundCalls:
    """The pybullet functions used every step, bound to one client id."""

    _NAMES = ("stepSimulation", "getJointStates", "getBasePositionAndOrientation",
              "getBaseVelocity", "getContactPoints", "setJointMotorControlArray",
              "applyExternalForce", "resetBasePositionAndOrientation", "resetBaseVelocity")

    def __init__(self, client: BulletClient) -> None:
        cid = client._client
        for name in self._NAMES:
            setattr(self, name, partial(getattr(p, name), physicsClientId=cid))


@dataclass(frozen=True)
class BallSpec:
    """Physical properties of a ball.

    The board's own surface has friction 1, rolling and spinning friction 0 and restitution 1,
    so Bullet's combination rules (products and sums) make these the effective ball-board values.

    Attributes:
        mass: kg.
        radius: m.
        lateral_friction: Coulomb coefficient, unitless.
        rolling_friction: Bullet's rolling friction; keep <= 1e-4, larger values stop a small
            ball on a 5 degree slope (PHYSICS.md).
        spinning_friction: about the contact normal.
        restitution: coefficient of restitution against the plate and walls.
        linear_damping: Bullet linear damping, 1/s.
        angular_damping: Bullet angular damping, 1/s.
        drag: quadratic air drag coefficient, N s^2/m^2 (force ``-drag * |v| * v``).
        inertia_factor: moment of inertia over ``mass * radius^2``: 0.4 solid, 2/3 thin shell.
    """

    mass: float
    radius: float
    lateral_friction: float = 0.3
    rolling_friction: float = 1e-5
    spinning_friction: float = 1e-5
    restitution: float = 0.3
    linear_damping: float = 0.0
    angular_damping: float = 0.0
    drag: float = 0.0
    inertia_factor: float = 0.4

    def __post_init__(self) -> None:
        for name in ("mass", "radius"):
            if not getattr(self, name) > 0:
                raise ValueError(f"BallSpec.{name} must be positive, got {getattr(self, name)}")
        if not 0 <= self.rolling_friction <= 1e-4:
            raise ValueError(
                f"BallSpec.rolling_friction must be in [0, 1e-4], got {self.rolling_friction}"
            )


def _sphere_mass(radius: float, density: float) -> float:
    return density * 4.0 / 3.0 * math.pi * radius**3


BALLS: dict[str, BallSpec] = {
    # The classic labyrinth ball: 1/2 inch chrome steel (7850 kg/m^3).
    "steel": BallSpec(mass=_sphere_mass(0.00635, 7850.0), radius=0.00635, restitution=0.3),
    # A 16 mm glass marble (2500 kg/m^3), a little bouncier.
    "glass": BallSpec(mass=_sphere_mass(0.008, 2500.0), radius=0.008, restitution=0.5),
    # An 18 mm wooden bead (700 kg/m^3): rougher and slower.
    "wood": BallSpec(
        mass=_sphere_mass(0.009, 700.0), radius=0.009, lateral_friction=0.5,
        rolling_friction=1e-4, restitution=0.4,
    ),
    # An 18 mm air-filled shell of 0.3 g: drag = rho_air * C_d * pi * r^2 / 2 with C_d = 0.47.
    "balloon": BallSpec(
        mass=0.0003, radius=0.009, lateral_friction=0.5, restitution=0.6,
        drag=0.5 * 1.2 * 0.47 * math.pi * 0.009**2, inertia_factor=2.0 / 3.0,
    ),
}


@dataclass
class BoardEvents:
    """What happened during one :meth:`Board.step`.

    Attributes:
        new_contacts: wall contacts (ball against a wall box) that began this step.
        impulse: summed normal impulse of the ball on the walls this step, N s.
        fell: the ball left the board outline or dropped below the plate (sticky).
        in_hole: the ball was captured by a hole (sticky; exclusive with ``fell``).
        on_goal: the ball centre is within ``goal_radius`` of the goal pad.
    """

    new_contacts: int = 0
    impulse: float = 0.0
    fell: bool = False
    in_hole: bool = False
    on_goal: bool = False


def wall_rectangles(walls: np.ndarray) -> np.ndarray:
    """Cover the wall cells with few disjoint rectangles (greedy maximal rectangles).

    Runs the greedy cover row-first and column-first and keeps the one with fewer boxes.

    Args:
        walls: ``(H, W)`` bool grid.

    Returns:
        ``(K, 4)`` int rows ``(r0, c0, r1, c1)``, half-open cell ranges.
    """

    def cover(grid: np.ndarray) -> list[tuple[int, int, int, int]]:
        todo = grid.copy()
        rects = []
        for r, c in np.argwhere(grid):
            if not todo[r, c]:
                continue
            c1 = c
            while c1 < grid.shape[1] and todo[r, c1]:
                c1 += 1
            r1 = r + 1
            while r1 < grid.shape[0] and todo[r1, c:c1].all():
                r1 += 1
            todo[r:r1, c:c1] = False
            rects.append((int(r), int(c), int(r1), int(c1)))
        return rects

    rows_first = cover(walls)
    cols_first = [(c0, r0, c1, r1) for r0, c0, r1, c1 in cover(walls.T)]
    best = rows_first if len(rows_first) <= len(cols_first) else cols_first
    return np.array(best, dtype=int).reshape(-1, 4)


class Board:
    """A tilting labyrinth board with one ball, in its own PyBullet client.

    Args:
        maze: the layout.
        ball: a preset name from :data:`BALLS` or a :class:`BallSpec`.
        actuator: ``"pid"``: a PID per axis on the angle error, run every control step, whose
            output is the joint's target velocity (reference, section 3.1); ``"direct"``: the
            joint motor's own position servo, reaching the command as fast as ``max_speed`` and
            ``max_torque`` allow.
        max_angle_deg: mechanical tilt limit per axis (joint limits and command clipping), deg.
        pid_gains: ``(kp, ki, kd)`` of the ``pid`` actuator in (rad/s)/rad, (rad/s)/(rad s),
            (rad/s)/(rad/s); None for the tuned defaults :attr:`DEFAULT_PID_GAINS`.
        max_speed: joint speed limit, rad/s.
        max_torque: joint motor torque limit, N m.
        dt: control period (one :meth:`step`), s.
        substeps: physics substeps per control period (``dt / substeps`` is Bullet's step).
        wall_height: m.
        gui: open the PyBullet GUI and pace :meth:`step` to real time.
        goal_radius: distance from the goal pad centre that counts as on the goal, m; None for
            half a cell.
        max_lift_speed: ``pid`` only: the largest speed, normal to the plate, at which the
            plate under the ball may move, m/s (the turn rate is scaled down as the ball gets
            further from the axes); None for no limit. 0.3 m/s throws the ball at most
            ``0.3^2 / (2 g)`` = 4.6 mm high, well below the walls.
        max_lift_accel: ``pid`` with ``max_lift_speed`` only: the largest acceleration of the
            plate under the ball, normal to the plate, m/s^2; g keeps the ball on the plate.
        hole_radius: capture radius of a hole, m; None for ``0.4 * cell_size`` (8 mm on 2 cm
            cells: a little wider than the steel ball's 6.35 mm radius).
    """

    # The velocity-driven joint integrates the PID output, so proportional action alone has no
    # steady-state error: kp = 50 /s halves the error every 10 ms step without overshoot (5
    # degrees settle to 2 % in 70-90 ms, 140 ms with the ball in a corner of the 25x25 board).
    # An integral term only adds overshoot here, and a rate term only rescales kp.
    DEFAULT_PID_GAINS = (50.0, 0.0, 0.0)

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
        goal_radius: float | None = None,
        hole_radius: float | None = None,
        max_lift_speed: float | None = 0.3,
        max_lift_accel: float = GRAVITY,
    ) -> None:
        self.client: BulletClient | None = None
        if isinstance(ball, str):
            if ball not in BALLS:
                raise ValueError(f"unknown ball preset {ball!r}; known: {', '.join(BALLS)}")
            ball = BALLS[ball]
        if actuator not in ("pid", "direct"):
            raise ValueError(f"unknown actuator {actuator!r}; known: pid, direct")
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
            raise ValueError(f"substeps must be a positive int, got {substeps!r}")
        for name, value in (("dt", dt), ("max_angle_deg", max_angle_deg),
                            ("max_speed", max_speed), ("max_torque", max_torque),
                            ("wall_height", wall_height)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        gains = self.DEFAULT_PID_GAINS if pid_gains is None else tuple(map(float, pid_gains))
        if len(gains) != 3 or not all(np.isfinite(gains)):
            raise ValueError(f"pid_gains must be three finite numbers (kp, ki, kd): {pid_gains}")
        self.maze, self.ball, self.actuator = maze, ball, actuator
        self.max_angle = math.radians(max_angle_deg)
        self.pid_gains, self.max_speed, self.max_torque = gains, float(max_speed), float(max_torque)
        self.substeps, self.wall_height, self.gui = int(substeps), float(wall_height), gui
        self._dt = float(dt)
        if max_lift_speed is not None and not max_lift_speed > 0:
            raise ValueError(f"max_lift_speed must be positive or None, got {max_lift_speed!r}")
        self.max_lift_speed = None if max_lift_speed is None else float(max_lift_speed)
        if not max_lift_accel > 0:
            raise ValueError(f"max_lift_accel must be positive, got {max_lift_accel!r}")
        self.max_lift_accel = float(max_lift_accel)
        cs = maze.cell_size
        self.goal_radius = 0.5 * cs if goal_radius is None else float(goal_radius)
        self.hole_radius = 0.4 * cs if hole_radius is None else float(hole_radius)
        self._half = (0.5 * maze.size_m[0], 0.5 * maze.size_m[1])

        self.client = BulletClient(connection_mode=p.GUI if gui else p.DIRECT)
        c = self.client
        c.setGravity(0.0, 0.0, -GRAVITY)
        c.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=self.substeps)
        # The per-step calls skip BulletClient's attribute lookup (a measurable cost per call).
        self._fast = _BoundCalls(c)
        self._rects = wall_rectangles(maze.walls)
        self._boxes = self._box_geometry(self._rects)  # (K, 4) cx, cy, hx, hy in metres
        self._hole_xy = maze.cell_to_world(np.argwhere(maze.holes)).reshape(-1, 2)
        self.board_id = self._build_board()
        self.ball_id = self._build_ball()
        self._goal_id = self._build_goal_marker()
        self._view = self._projection = None
        self._j_min = 0.1 * ball.mass * GRAVITY * self._dt  # N s: a tenth of the ball's weight
        self._vel_world = (0.0, 0.0, 0.0)
        self._forces = (self.max_torque, self.max_torque)
        self.reset(maze.cell_to_world(maze.free_cells()[0]))

    # ------------------------------------------------------------------ building
    def _box_geometry(self, rects: np.ndarray) -> np.ndarray:
        cs = self.maze.cell_size
        h, w = self.maze.shape
        cx = ((rects[:, 1] + rects[:, 3]) / 2.0 - w / 2.0) * cs
        cy = (h / 2.0 - (rects[:, 0] + rects[:, 2]) / 2.0) * cs
        return np.stack([cx, cy, (rects[:, 3] - rects[:, 1]) * cs / 2,
                         (rects[:, 2] - rects[:, 0]) * cs / 2], axis=1)

    def _build_board(self) -> int:
        """The gimbal: base -> x joint -> y joint (plate) -> fixed hole-decor and wall links.

        Every link's frame sits on the pivot (the plate's top centre), and so does its mass
        centre (a counterweighted gimbal): gravity loads neither motor.
        """
        c, (hx, hy), t, wall_h = self.client, self._half, PLATE_THICKNESS, self.wall_height
        # (mass kg, inertia diagonal kg m^2, collision, visual, joint type, axis, parent link)
        links = [(0.05, [1e-5] * 3, -1, -1, p.JOINT_REVOLUTE, [1, 0, 0], -1)]
        plate_inertia = self._box_inertia(np.array([[0.0, 0.0, hx, hy]]), t, -t / 2)
        links.append((
            plate_inertia.pop(), plate_inertia,
            c.createCollisionShape(p.GEOM_BOX, halfExtents=[hx, hy, t / 2],
                                   collisionFramePosition=[0, 0, -t / 2]),
            c.createVisualShape(p.GEOM_BOX, halfExtents=[hx, hy, t / 2],
                                visualFramePosition=[0, 0, -t / 2],
                                rgbaColor=[0.85, 0.72, 0.5, 1]),
            p.JOINT_REVOLUTE, [0, 1, 0], _X_JOINT))
        # Decor: the holes as dark discs just above the plate (visual only, no collision).
        for start in range(0, len(self._hole_xy), SHAPES_PER_LINK):
            chunk = self._hole_xy[start:start + SHAPES_PER_LINK]
            k = len(chunk)
            vis = c.createVisualShapeArray(
                shapeTypes=[p.GEOM_CYLINDER] * k, radii=[self.hole_radius] * k, lengths=[2e-4] * k,
                visualFramePositions=[[x, y, 1e-4] for x, y in chunk])
            links.append((1e-3, [1e-8] * 3, -1, vis, p.JOINT_FIXED, [0, 0, 1], _PLATE))
        n_decor = len(links) - 2
        # Walls: at most SHAPES_PER_LINK boxes per link (more are silently dropped).
        for start in range(0, len(self._boxes), SHAPES_PER_LINK):
            chunk = self._boxes[start:start + SHAPES_PER_LINK]
            ext = [[bx, by, wall_h / 2] for _, _, bx, by in chunk]
            pos = [[x, y, wall_h / 2] for x, y, _, _ in chunk]
            kinds = [p.GEOM_BOX] * len(chunk)
            inertia = self._box_inertia(chunk, wall_h, wall_h / 2)
            links.append((
                inertia.pop(), inertia,
                c.createCollisionShapeArray(shapeTypes=kinds, halfExtents=ext,
                                            collisionFramePositions=pos),
                c.createVisualShapeArray(shapeTypes=kinds, halfExtents=ext,
                                         visualFramePositions=pos),
                p.JOINT_FIXED, [0, 0, 1], _PLATE))
        masses, inertias, cols, viss, joints, axes, parents = (
            list(v) for v in zip(*links, strict=True))
        n = len(links)
        board = c.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
            basePosition=[0, 0, 0], linkMasses=masses, linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss, linkPositions=[[0, 0, 0]] * n,
            linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[i + 1 for i in parents],  # 0 is the base, link i is i + 1
            linkJointTypes=joints, linkJointAxis=axes)
        for link in range(n):
            # Friction 1, restitution 1, no rolling friction: the ball's values are effective.
            c.changeDynamics(board, link, localInertiaDiagonal=inertias[link], lateralFriction=1.0,
                             rollingFriction=0.0, spinningFriction=0.0, restitution=1.0,
                             linearDamping=0.0, angularDamping=0.0)
        for j in _JOINTS:
            c.changeDynamics(board, j, jointLowerLimit=-self.max_angle,
                             jointUpperLimit=self.max_angle)
        self._wall_links = frozenset(range(_PLATE + 1 + n_decor, n))
        for link in range(_PLATE + 1, n):
            colour = [0.45, 0.3, 0.15, 1] if link in self._wall_links else [0.05, 0.05, 0.05, 1]
            c.changeVisualShape(board, link, rgbaColor=colour)
        n_boxes = sum(len(c.getCollisionShapeData(board, link)) for link in self._wall_links)
        if n_boxes != len(self._boxes):  # guards SHAPES_PER_LINK against another pybullet
            raise RuntimeError(f"pybullet kept {n_boxes} of {len(self._boxes)} wall boxes")
        return board

    @staticmethod
    def _box_inertia(boxes: np.ndarray, height: float, z: float) -> list[float]:
        """Diagonal inertia about the pivot of wooden boxes ``(cx, cy, hx, hy)``, then the mass.

        The mass centre is taken on the pivot (a counterweighted gimbal), so gravity puts no
        load on the motors; the inertia is the boxes' own about the pivot axes.
        """
        cx, cy, hx, hy = boxes.T
        m = WOOD_DENSITY * 4 * hx * hy * height
        ixx = m * ((2 * hy) ** 2 + height**2) / 12 + m * (cy**2 + z**2)
        iyy = m * ((2 * hx) ** 2 + height**2) / 12 + m * (cx**2 + z**2)
        izz = m * ((2 * hx) ** 2 + (2 * hy) ** 2) / 12 + m * (cx**2 + cy**2)
        return [float(ixx.sum()), float(iyy.sum()), float(izz.sum()), float(m.sum())]

    def _build_ball(self) -> int:
        c, b = self.client, self.ball
        col = c.createCollisionShape(p.GEOM_SPHERE, radius=b.radius)
        vis = c.createVisualShape(p.GEOM_SPHERE, radius=b.radius, rgbaColor=[0.75, 0.75, 0.8, 1])
        ball = c.createMultiBody(baseMass=b.mass, baseCollisionShapeIndex=col,
                                 baseVisualShapeIndex=vis, basePosition=[0, 0, b.radius])
        c.changeDynamics(ball, -1, lateralFriction=b.lateral_friction,
                         rollingFriction=b.rolling_friction, spinningFriction=b.spinning_friction,
                         restitution=b.restitution, linearDamping=b.linear_damping,
                         angularDamping=b.angular_damping,
                         localInertiaDiagonal=[b.inertia_factor * b.mass * b.radius**2] * 3)
        return ball

    def _build_goal_marker(self) -> int:
        """A thin green disc with no collision shape; posed onto the plate when drawn."""
        vis = self.client.createVisualShape(p.GEOM_CYLINDER, radius=self.goal_radius,
                                            length=2e-4, rgbaColor=[0.1, 0.75, 0.2, 1])
        return self.client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1,
                                           baseVisualShapeIndex=vis, basePosition=[0, 0, -1])

    # ------------------------------------------------------------------ properties
    @property
    def dt(self) -> float:
        """Control period, s (one :meth:`step`)."""
        return self._dt

    # ------------------------------------------------------------------ episode
    def reset(self, ball_xy, tilt=(0.0, 0.0), goal_xy=None) -> None:
        """Put the ball at rest on the plate and the board at rest at a tilt.

        Args:
            ball_xy: ``(2,)`` ball centre in the board frame, m; must lie in a free cell with
                the ball clear of every wall.
            tilt: ``(2,)`` board tilt, rad (clipped to the mechanical limit); also the command.
            goal_xy: ``(2,)`` goal pad centre in the board frame, m, or None for no goal.

        Raises:
            ValueError: a position off the board, on a wall or hole, or overlapping a wall.
        """
        xy = self._check_xy(ball_xy, "ball_xy")
        problem = None
        if not self.maze.is_free_point(xy):
            problem = "is not in a free cell"
        elif self._wall_distance(xy) < self.ball.radius - 1e-9:
            problem = "overlaps a wall"
        if problem is not None:
            r, col = self.maze.world_to_cell(xy)
            raise ValueError(
                f"ball_xy ({xy[0]:.4f}, {xy[1]:.4f}) m (cell {r}, {col}) {problem} "
                f"of layout {self.maze.name!r}")
        self._goal = None if goal_xy is None else self._check_xy(goal_xy, "goal_xy")
        self._command = self._clip_tilt(tilt, "tilt")
        c = self.client
        qx, qy = -self._command[1], self._command[0]
        c.resetJointState(self.board_id, _X_JOINT, qx, 0.0)
        c.resetJointState(self.board_id, _Y_JOINT, qy, 0.0)
        pos = self._to_world(qx, qy, (xy[0], xy[1], self.ball.radius))
        c.resetBasePositionAndOrientation(self.ball_id, pos, [0, 0, 0, 1])
        c.resetBaseVelocity(self.ball_id, [0, 0, 0], [0, 0, 0])
        self._set_captured(None)
        self._integral = [0.0, 0.0]
        self._rates = (0.0, 0.0)
        self._fell = False
        self._contacts: frozenset = frozenset()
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
            What happened during the step; wall contacts are judged from the last substep's
            contact points plus the ball's momentum change over the step.
        """
        fast = self._fast
        if self.actuator == "pid":
            self._rates = ux, uy = self._pid_rates()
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
        vx, vy, vz = self._vel_world
        px, py, pz = self._pos_world
        qx, qy = -self._tilt[1], self._tilt[0]
        cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
        # Board angular velocity in the world: outer joint about x, inner about the turned y.
        wx, wy = -self._tilt_rate[1], self._tilt_rate[0]
        wy, wz = wy * cx, wy * sx
        # Velocity relative to the plate (v - w x p), then world -> board with Ry(qy)^T Rx(qx)^T
        # (written out: numpy's cross and 3x3 products cost more than the physics step).
        rx = vx - (wy * pz - wz * py)
        ry = vy - (wz * px - wx * pz)
        rz = vz - (wx * py - wy * px)
        return np.array((cy * rx + sx * sy * ry - cx * sy * rz, cx * ry + sx * rz))

    def tilt(self) -> np.ndarray:
        """``(2,)`` actual tilt, rad."""
        return np.array(self._tilt)

    def tilt_velocity(self) -> np.ndarray:
        """``(2,)`` tilt rate, rad/s."""
        return np.array(self._tilt_rate)

    @property
    def command(self) -> np.ndarray:
        """``(2,)`` current target tilt, rad."""
        return np.array(self._command)

    @property
    def wall_boxes(self) -> np.ndarray:
        """``(K, 4)`` wall boxes ``(cx, cy, half_x, half_y)`` in the board frame, m."""
        return self._boxes.copy()

    # ------------------------------------------------------------------ state
    def save_state(self) -> dict:
        """A snapshot of the simulation and the actuator; see :meth:`restore_state`."""
        return {"bullet": self.client.saveState(), "command": self._command,
                "integral": list(self._integral), "rates": self._rates, "fell": self._fell,
                "captured": self._captured, "contacts": self._contacts, "goal": self._goal}

    def restore_state(self, state: dict) -> None:
        """Return exactly to a snapshot from :meth:`save_state` of this board."""
        self.client.restoreState(stateId=state["bullet"])
        self._command, self._integral = state["command"], list(state["integral"])
        self._rates = state["rates"]
        self._fell, self._contacts, self._goal = state["fell"], state["contacts"], state["goal"]
        self._set_captured(state["captured"])
        self._apply_motors()
        self._read_state()

    # ------------------------------------------------------------------ pictures
    def camera_image(self, width: int = 128, height: int = 128) -> np.ndarray:
        """Overhead view of the board (TinyRenderer): ``(height, width, 3)`` uint8 RGB."""
        c = self.client
        if self._view is None:
            w, h = self.maze.size_m
            dist = 1.0
            fov = 2 * math.degrees(math.atan(0.55 * max(w, h) / dist))
            self._view = c.computeViewMatrix([0, 0, dist], [0, 0, 0], [0, 1, 0])
            self._projection = c.computeProjectionMatrixFOV(fov, 1.0, 0.1, 2.0)
        self._place_goal_marker()
        # An aspect ratio other than 1 would need its own projection; the board is centred.
        img = c.getCameraImage(width, height, self._view, self._projection,
                               renderer=p.ER_TINY_RENDERER,
                               flags=p.ER_NO_SEGMENTATION_MASK)[2]
        return np.asarray(img, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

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
        arr = np.asarray(xy, dtype=float).reshape(-1)
        if arr.shape != (2,) or not np.isfinite(arr).all():
            raise ValueError(f"{what} must be two finite numbers (x, y) in metres, got {xy!r}")
        return arr

    def _clip_tilt(self, tilt, what: str) -> tuple[float, float]:
        arr = np.asarray(tilt, dtype=float).reshape(-1)
        if arr.shape != (2,) or not np.isfinite(arr).all():
            raise ValueError(f"{what} must be two finite tilt angles in radians, got {tilt!r}")
        return tuple(np.clip(arr, -self.max_angle, self.max_angle).tolist())

    def _wall_distance(self, xy: np.ndarray) -> float:
        """Distance from a board point to the nearest wall box, m (0 inside one)."""
        d = np.maximum(np.abs(xy - self._boxes[:, :2]) - self._boxes[:, 2:], 0.0)
        return float(np.sqrt((d**2).sum(axis=1)).min()) if len(d) else math.inf

    def _pid_rates(self) -> tuple[float, float]:
        """The ``pid`` actuator: target tilt rates ``(ux, uy)`` in rad/s for this control step.

        Reference, section 3.1: a PID per axis whose output is clipped harder the further the
        ball is from the centre. Here the clip is physical: turning about y at rate ``ux``
        moves the plate under the ball, normal to the plate, at ``ux * x`` (about x: ``uy *
        y``). With the lever ``L = |x| + |y|`` each axis keeps to ``max_lift_speed / L`` and
        changes its rate by at most ``max_lift_accel / L`` per second, braking in time
        (``|u| <= sqrt(2 a |error|)``), so the plate neither throws the ball nor drops away
        from it.
        """
        kp, ki, kd = self.pid_gains
        dt, vmax = self._dt, self.max_speed
        amax = math.inf
        if self.max_lift_speed is not None and self._captured is None:
            lever = max(abs(self._pos_board[0]) + abs(self._pos_board[1]), 1e-3)
            vmax = min(vmax, self.max_lift_speed / lever)
            amax = self.max_lift_accel / lever
        out = []
        for i in (0, 1):
            err = self._command[i] - self._tilt[i]
            # Anti-windup: the integral term alone never asks for more than the speed limit.
            lim = self.max_speed / ki if ki > 0 else 0.0
            self._integral[i] = min(max(self._integral[i] + err * dt, -lim), lim)
            # Derivative on the measured rate, so a command jump gives no kick.
            u = kp * err + ki * self._integral[i] - kd * self._tilt_rate[i]
            brake = math.sqrt(2.0 * amax * abs(err)) if amax < math.inf else vmax
            u = min(max(u, -min(vmax, brake)), min(vmax, brake))
            rate = self._tilt_rate[i]
            out.append(min(max(u, rate - amax * dt), rate + amax * dt))
        return out[0], out[1]

    def _apply_motors(self) -> None:
        """Hand the motors their current targets (after a reset, restore or new command).

        ``direct``: the joint's position servo with speed and torque limits; ``pid``: the last
        target rates, so that even bare ``stepSimulation`` calls continue the same motion.
        """
        if self.actuator == "pid":
            ux, uy = self._rates
            self._fast.setJointMotorControlArray(self.board_id, _JOINTS, p.VELOCITY_CONTROL,
                                                 targetVelocities=(-uy, ux), forces=self._forces)
            return
        for joint, target in ((_X_JOINT, -self._command[1]), (_Y_JOINT, self._command[0])):
            self.client.setJointMotorControl2(
                self.board_id, joint, p.POSITION_CONTROL, targetPosition=target,
                force=self.max_torque, maxVelocity=self.max_speed, positionGain=1.0)

    @staticmethod
    def _rotation(qx: float, qy: float) -> np.ndarray:
        """Plate-to-world rotation ``Rx(qx) @ Ry(qy)``: ``(3, 3)``."""
        cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
        return np.array([[cy, 0.0, sy], [sx * sy, cx, -sx * cy], [-cx * sy, sx, cx * cy]])

    def _to_world(self, qx: float, qy: float, point) -> list[float]:
        return self._rotation(qx, qy).dot(point).tolist()

    def _read_state(self) -> None:
        """Cache joint states and the ball pose after a step (one call each)."""
        c = self._fast
        (qx, wx, *_), (qy, wy, *_) = c.getJointStates(self.board_id, _JOINTS)
        self._tilt = (qy, -qx)
        self._tilt_rate = (wy, -wx)
        if self._captured is not None:  # held in its hole, below the plate, moving with it
            hx, hy = self._captured
            pos = self._to_world(qx, qy, (hx, hy, -self.ball.radius))
            c.resetBasePositionAndOrientation(self.ball_id, pos, [0, 0, 0, 1])
            c.resetBaseVelocity(self.ball_id, [0, 0, 0], [0, 0, 0])
        self._pos_world = c.getBasePositionAndOrientation(self.ball_id)[0]
        self._vel_world = c.getBaseVelocity(self.ball_id)[0]
        # World -> board: the pivot is the world origin, so only Rx(qx) Ry(qy) is undone
        # (written out: a 3x3 numpy product costs more than the rest of this method).
        px, py, pz = self._pos_world
        cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
        self._pos_board = (cy * px + sx * sy * py - cx * sy * pz, cx * py + sx * pz,
                           sy * px - sx * cy * py + cx * cy * pz)

    def _set_captured(self, hole_xy) -> None:
        """Hold the ball in a hole (no contact with the board) or release it (None)."""
        was = getattr(self, "_captured", None)
        self._captured = hole_xy
        if (was is None) != (hole_xy is None):
            enable = int(hole_xy is None)
            for link in range(self.client.getNumJoints(self.board_id)):
                self.client.setCollisionFilterPair(self.ball_id, self.board_id, -1, link, enable)

    def _events(self, vel_before: tuple[float, float, float]) -> BoardEvents:
        x, y, z = self._pos_board
        ev = BoardEvents()
        # Only the last substep's contacts are reported, so a bounce inside the step shows as
        # a point just separated with no force. The impulse is therefore taken from the ball's
        # momentum change along the wall normal (gravity removed), or the last force if larger.
        (v1x, v1y, v1z), (v0x, v0y, v0z) = self._vel_world, vel_before
        dvx, dvy, dvz = v1x - v0x, v1y - v0y, v1z - v0z + GRAVITY * self._dt
        keys, normals, impulse = set(), [], 0.0
        for pt in self._fast.getContactPoints(self.ball_id, self.board_id):
            if pt[4] not in self._wall_links or pt[8] > _CONTACT_NEAR:
                continue
            n = pt[7]  # world frame, from the wall towards the ball
            j = self.ball.mass * (dvx * n[0] + dvy * n[1] + dvz * n[2])
            if pt[8] > _CONTACT_TOL and j < self._j_min:
                continue  # near, but it neither touches nor pushed the ball
            keys.add(self._box_index(pt[6]))
            # One wall face counted once, even where it is made of two boxes.
            if all(abs(n[0] * m[0] + n[1] * m[1] + n[2] * m[2]) < 0.9 for m in normals):
                normals.append(n)
                impulse += max(j, pt[9] * self._dt)
        keys = frozenset(keys)
        ev.new_contacts, ev.impulse = len(keys - self._contacts), impulse
        self._contacts = keys
        if self._captured is None and not self._fell:
            if abs(x) > self._half[0] or abs(y) > self._half[1] or z < 0.0:
                self._fell = True
            elif len(self._hole_xy) and z < 1.5 * self.ball.radius:  # on the plate, not flying
                d2 = ((self._hole_xy - (x, y)) ** 2).sum(axis=1)
                i = int(d2.argmin())
                if d2[i] < self.hole_radius**2:
                    self._set_captured(tuple(self._hole_xy[i]))
                    self._read_state()
        ev.fell, ev.in_hole = self._fell, self._captured is not None
        if self._goal is not None and self._captured is None and not self._fell:
            ev.on_goal = (x - self._goal[0]) ** 2 + (y - self._goal[1]) ** 2 <= self.goal_radius**2
        if self.gui:
            self._place_goal_marker()
        return ev

    def _box_index(self, world_point) -> int:
        """Which wall box a contact point (world frame) lies on."""
        qx, qy = -self._tilt[1], self._tilt[0]
        xy = self._rotation(qx, qy).T.dot(world_point)[:2]
        d = np.maximum(np.abs(xy - self._boxes[:, :2]) - self._boxes[:, 2:], 0.0)
        return int((d**2).sum(axis=1).argmin())

    def _place_goal_marker(self) -> None:
        qx, qy = -self._tilt[1], self._tilt[0]
        if self._goal is None:
            pos, orn = [0, 0, -1], [0, 0, 0, 1]
        else:
            pos = self._to_world(qx, qy, (self._goal[0], self._goal[1], 1e-4))
            orn = self.client.getQuaternionFromEuler([qx, 0, 0])
            orn = self.client.multiplyTransforms([0, 0, 0], orn, [0, 0, 0],
                                                 self.client.getQuaternionFromEuler([0, qy, 0]))[1]
        self.client.resetBasePositionAndOrientation(self._goal_id, pos, orn)
