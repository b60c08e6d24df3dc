"""Frames of the tilting board: joint angles, plate rotation, board <-> world.

Tilt convention (ARCHITECTURE.md): ``tilt[0] > 0`` lets gravity accelerate the ball towards
``+x`` of the board, ``tilt[1] > 0`` towards ``+y``. A positive turn about ``+y`` lowers the ``+x``
edge and a positive turn about ``+x`` raises the ``+y`` edge, so ``tilt = (q_y, -q_x)`` for the
joint angles ``q_x`` (outer joint, about world x) and ``q_y`` (inner joint, about the turned y).
The pivot, on the plate's top surface at its centre, is the world origin.

These functions run every control step, so the 3x3 products are written out: numpy's small-matrix
calls cost more than the physics step.
"""

from __future__ import annotations

import math

import numpy as np


def joints_of_tilt(tilt) -> tuple[float, float]:
    """Joint angles ``(q_x, q_y)`` for a tilt ``(tx, ty)``."""
    return -float(tilt[1]), float(tilt[0])


def rotation(qx: float, qy: float) -> np.ndarray:
    """Plate-to-world rotation ``Rx(qx) @ Ry(qy)``: ``(3, 3)``."""
    cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
    return np.array([[cy, 0.0, sy], [sx * sy, cx, -sx * cy], [-cx * sy, sx, cx * cy]])


def board_to_world(qx: float, qy: float, point) -> list[float]:
    """A board-frame point ``(3,)`` in the world, m."""
    return rotation(qx, qy).dot(point).tolist()


def world_to_board(qx: float, qy: float, p) -> tuple[float, float, float]:
    """A world point ``(3,)`` in the board frame, m (``Rx(qx) Ry(qy)`` undone)."""
    px, py, pz = p
    cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
    return (cy * px + sx * sy * py - cx * sy * pz, cx * py + sx * pz,
            sy * px - sx * cy * py + cx * cy * pz)


def velocity_on_board(tilt, tilt_rate, pos_world, vel_world) -> np.ndarray:
    """``(2,)`` a point's velocity relative to the plate, in the board frame, m/s.

    Args:
        tilt: ``(2,)`` board tilt, rad.
        tilt_rate: ``(2,)`` tilt rate, rad/s.
        pos_world: ``(3,)`` the point in the world, m.
        vel_world: ``(3,)`` its world velocity, m/s.
    """
    vx, vy, vz = vel_world
    px, py, pz = pos_world
    qx, qy = -tilt[1], tilt[0]
    cx, sx, cy, sy = math.cos(qx), math.sin(qx), math.cos(qy), math.sin(qy)
    # Board angular velocity in the world: outer joint about x, inner about the turned y.
    wx, wy = -tilt_rate[1], tilt_rate[0]
    wy, wz = wy * cx, wy * sx
    # Velocity relative to the plate (v - w x p), then world -> board with Ry(qy)^T Rx(qx)^T.
    rx = vx - (wy * pz - wz * py)
    ry = vy - (wz * px - wx * pz)
    rz = vz - (wx * py - wy * px)
    return np.array((cy * rx + sx * sy * ry - cx * sy * rz, cx * ry + sx * rz))
