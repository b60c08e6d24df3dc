"""The PyBullet bodies of a board: the gimbal with its plate and walls, the ball, the goal pad.

The board is one fixed-base multibody (reference, section 3.1 "Base-Board"): a base, a link
turning about the world x axis, the plate turning about its own y axis, and the walls fixed to the
plate. It is written as a URDF and loaded, because a URDF link may hold any number of collision
boxes in one compound shape: ``createCollisionShapeArray`` keeps only 16, and spreading boxes over
many links makes every step slower with the link count (PHYSICS.md; a 150 x 150-cell maze has
about 3000 wall rectangles). The walls are the board's own rectangles plus the frame around the
playing area, so the box count follows the board, not the resolution it was drawn at.

Every link's frame sits on the pivot (the plate's top centre), and so does its mass centre (a
counterweighted gimbal): gravity loads neither motor.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

from maze.camera import MARKER_THICKNESS, fiducials
from maze.geometry import FRAME_THICKNESS, Geometry

WOOD_DENSITY = 700.0  # kg/m^3, plate and walls
PLATE_THICKNESS = 0.006  # m
X_JOINT, Y_JOINT = 0, 1  # joint indices (and link indices of the gimbal and the plate)
PLATE_LINK, WALL_LINK = 1, 2
PLATE_RGBA = (0.85, 0.72, 0.5, 1.0)
WALL_RGBA = (0.45, 0.3, 0.15, 1.0)
HOLE_RGBA = (0.05, 0.05, 0.05, 1.0)
BALL_RGBA = (0.75, 0.75, 0.8, 1.0)
GOAL_RGBA = (0.1, 0.75, 0.2, 1.0)
CYLINDER_MARGIN = 0.001  # m: the TinyRenderer draws a cylinder this much wider...
CYLINDER_POLYGON = math.sqrt(16 * math.sin(2 * math.pi / 16) / (2 * math.pi))  # ...as a 16-gon


@dataclass(frozen=True)
class BoardBody:
    """What the board's multibody is made of.

    Attributes:
        body_id: the multibody's PyBullet id.
        boxes: ``(K, 4)`` wall boxes ``(cx, cy, half_x, half_y)`` in the board frame, metres
            (the walls first, then the four frame boxes).
        n_frame: how many of the last boxes are the frame.
    """

    body_id: int
    boxes: np.ndarray
    n_frame: int


def box_inertia(boxes: np.ndarray, height: float, z: float) -> tuple[float, float, float, float]:
    """Diagonal inertia about the pivot of wooden boxes ``(cx, cy, hx, hy)``, and their mass.

    The mass centre is taken on the pivot (a counterweighted gimbal), so gravity puts no load on
    the motors; the inertia is the boxes' own about the pivot axes.

    Returns:
        ``(ixx, iyy, izz, mass)`` in kg m^2 and kg.
    """
    cx, cy, hx, hy = np.asarray(boxes, dtype=float).reshape(-1, 4).T
    m = WOOD_DENSITY * 4 * hx * hy * height
    ixx = m * ((2 * hy) ** 2 + height**2) / 12 + m * (cy**2 + z**2)
    iyy = m * ((2 * hx) ** 2 + height**2) / 12 + m * (cx**2 + z**2)
    izz = m * ((2 * hx) ** 2 + (2 * hy) ** 2) / 12 + m * (cx**2 + cy**2)
    return float(ixx.sum()), float(iyy.sum()), float(izz.sum()), float(m.sum())


def _f(v: float) -> str:
    return f"{float(v):.7f}"


def _rgba(c) -> str:
    return " ".join(f"{v:.3f}" for v in c)


def _inertial(mass: float, inertia) -> str:
    ixx, iyy, izz = (max(float(v), 1e-12) for v in inertia)
    return (f'<inertial><origin xyz="0 0 0"/><mass value="{max(mass, 1e-6):.9f}"/>'
            f'<inertia ixx="{ixx:.6e}" ixy="0" ixz="0" iyy="{iyy:.6e}" iyz="0" '
            f'izz="{izz:.6e}"/></inertial>')


def _box(kind: str, x: float, y: float, z: float, sx: float, sy: float, sz: float,
         material: str = "") -> str:
    return (f'<{kind}><origin xyz="{_f(x)} {_f(y)} {_f(z)}"/><geometry><box size="{_f(sx)} '
            f'{_f(sy)} {_f(sz)}"/></geometry>{material}</{kind}>')


def board_urdf(geometry: Geometry, max_angle: float, wall_height: float,
               plate_thickness: float = PLATE_THICKNESS,
               frame_thickness: float = FRAME_THICKNESS,
               hills: np.ndarray | None = None) -> tuple[str, np.ndarray]:
    """The board as URDF text, and its wall boxes ``(cx, cy, hx, hy)`` (walls, then frame).

    The fiducial markers of :func:`maze.camera.fiducials` are visual shapes only: patches on the
    frame's top corners (on the walls link) and at the plate's level outside them (on the plate
    link), so they tilt with the board and change nothing in the physics.

    Args:
        hills: ``(K, 4)`` spheres ``(x, y, z, radius)`` (board frame, m) whose tops rise through
            the plate: the relief of a warped plate (:class:`maze.perturb.WarpField`); collision
            shapes of the plate only (the picture stays that of a flat plate). None: flat.
    """
    rects = np.vstack([geometry.walls, geometry.frame(frame_thickness)])
    boxes = np.stack([(rects[:, 0] + rects[:, 2]) / 2, (rects[:, 1] + rects[:, 3]) / 2,
                      (rects[:, 2] - rects[:, 0]) / 2, (rects[:, 3] - rects[:, 1]) / 2], axis=1)
    hx, hy = geometry.half
    px, py = hx + frame_thickness, hy + frame_thickness
    t = plate_thickness
    ixx, iyy, izz, plate_mass = box_inertia(np.array([[0.0, 0.0, px, py]]), t, -t / 2)
    wxx, wyy, wzz, wall_mass = box_inertia(boxes, wall_height, wall_height / 2)
    mat = {name: f'<material name="{name}"><color rgba="{_rgba(c)}"/></material>'
           for name, c in (("plate", PLATE_RGBA), ("wall", WALL_RGBA), ("hole", HOLE_RGBA))}
    plate = [_inertial(plate_mass, (ixx, iyy, izz)),
             _box("collision", 0, 0, -t / 2, 2 * px, 2 * py, t),
             _box("visual", 0, 0, -t / 2, 2 * px, 2 * py, t, mat["plate"])]
    for x, y, z, radius in (() if hills is None else np.asarray(hills, dtype=float)):
        plate.append(f'<collision><origin xyz="{_f(x)} {_f(y)} {z:.9f}"/><geometry><sphere '
                     f'radius="{radius:.9f}"/></geometry></collision>')
    # Holes are a rule, not geometry (see maze.board); they are drawn as thin dark discs. The
    # TinyRenderer draws a cylinder as a 16-gon whose corners lie 1 mm outside its radius
    # (measured; tests/maze/test_camera.py pins it), so the drawn radius is chosen to give the
    # hole's own area.
    for x, y, r in geometry.holes:
        drawn = max(r / CYLINDER_POLYGON - CYLINDER_MARGIN, 1e-4)
        plate.append(f'<visual><origin xyz="{_f(x)} {_f(y)} 0.0001"/><geometry><cylinder '
                     f'radius="{_f(drawn)}" length="0.0002"/></geometry>{mat["hole"]}</visual>')
    for x0, y0, x1, y1 in geometry.pits:
        plate.append(_box("visual", (x0 + x1) / 2, (y0 + y1) / 2, 1e-4, x1 - x0, y1 - y0, 2e-4,
                          mat["hole"]))
    marks = fiducials(geometry.size, wall_height, frame_thickness)
    frame_marks = []
    for i, ((x, y, z), e, rgb) in enumerate(zip(marks.points, marks.edges, marks.rgb,
                                                strict=True)):
        colour = f'<material name="marker{i}"><color rgba="{_rgba((*rgb, 1.0))}"/></material>'
        (frame_marks if marks.frame_level[i] else plate).append(
            _box("visual", x, y, z + MARKER_THICKNESS / 2, e, e, MARKER_THICKNESS, colour))
    walls = [_inertial(wall_mass, (wxx, wyy, wzz))]
    for cx, cy, bx, by in boxes:
        walls.append(_box("collision", cx, cy, wall_height / 2, 2 * bx, 2 * by, wall_height))
        walls.append(_box("visual", cx, cy, wall_height / 2, 2 * bx, 2 * by, wall_height,
                          mat["wall"]))
    walls += frame_marks
    lim = f'<limit lower="{-max_angle:.9f}" upper="{max_angle:.9f}" effort="100" velocity="100"/>'
    dyn = '<dynamics damping="0" friction="0"/>'
    text = "\n".join([
        '<?xml version="1.0"?>', '<robot name="labyrinth">',
        f'<link name="base">{_inertial(0.0, (0, 0, 0))}</link>',
        f'<link name="gimbal">{_inertial(0.05, (1e-5, 1e-5, 1e-5))}</link>',
        '<link name="plate">', *plate, "</link>",
        '<link name="walls">', *walls, "</link>",
        '<joint name="tilt_x" type="revolute"><parent link="base"/><child link="gimbal"/>'
        f'<origin xyz="0 0 0"/><axis xyz="1 0 0"/>{lim}{dyn}</joint>',
        '<joint name="tilt_y" type="revolute"><parent link="gimbal"/><child link="plate"/>'
        f'<origin xyz="0 0 0"/><axis xyz="0 1 0"/>{lim}{dyn}</joint>',
        '<joint name="walls" type="fixed"><parent link="plate"/><child link="walls"/>'
        '<origin xyz="0 0 0"/></joint>',
        "</robot>", ""])
    return text, boxes


def build_board(client, geometry: Geometry, max_angle: float, wall_height: float,
                hills: np.ndarray | None = None) -> BoardBody:
    """Load the board multibody into ``client`` (a ``BulletClient``); ``hills`` as
    :func:`board_urdf`."""
    text, boxes = board_urdf(geometry, max_angle, wall_height, hills=hills)
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="labyrinth-board-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        body = client.loadURDF(path, basePosition=[0, 0, 0], useFixedBase=True,
                               flags=p.URDF_USE_INERTIA_FROM_FILE)
    finally:
        os.unlink(path)
    for link in (X_JOINT, PLATE_LINK, WALL_LINK):
        # Friction 1, restitution 1, no rolling friction: the ball's values are effective.
        client.changeDynamics(body, link, lateralFriction=1.0, rollingFriction=0.0,
                              spinningFriction=0.0, restitution=1.0, linearDamping=0.0,
                              angularDamping=0.0, jointDamping=0.0)
    return BoardBody(body, boxes, 4)


def build_ball(client, radius: float, mass: float, lateral_friction: float,
               rolling_friction: float, spinning_friction: float, restitution: float,
               linear_damping: float, angular_damping: float, inertia_factor: float) -> int:
    """A sphere body resting on the plate's pivot; returns its id."""
    col = client.createCollisionShape(p.GEOM_SPHERE, radius=radius)
    vis = client.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=list(BALL_RGBA))
    ball = client.createMultiBody(baseMass=mass, baseCollisionShapeIndex=col,
                                  baseVisualShapeIndex=vis, basePosition=[0, 0, radius])
    client.changeDynamics(ball, -1, lateralFriction=lateral_friction,
                          rollingFriction=rolling_friction, spinningFriction=spinning_friction,
                          restitution=restitution, linearDamping=linear_damping,
                          angularDamping=angular_damping,
                          localInertiaDiagonal=[inertia_factor * mass * radius**2] * 3)
    return ball


def build_goal_marker(client, radius: float) -> int:
    """A thin green disc with no collision shape; posed onto the plate when drawn."""
    vis = client.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=2e-4,
                                   rgbaColor=list(GOAL_RGBA))
    return client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1,
                                  baseVisualShapeIndex=vis, basePosition=[0, 0, -1])
