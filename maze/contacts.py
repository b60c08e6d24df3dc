"""What happens to the ball in a step: wall contacts, falls and holes.

Wall contacts are judged from PyBullet's contact points of the last substep plus the ball's
momentum change over the whole step: only the last substep's contacts are reported, so a bounce
inside the step shows as a point just separated with no force.

The hole rule (README, "Holes"): a ball falls into a hole once its centre is over the hole's
disc (or a grid's hole cell), while it rolls on the plate. On a real board the plate under a
ball whose centre has passed the rim no longer holds it: its weight acts inside the hole, so it
tips in about the rim; a ball can pass a hole's edge closely and roll on. Holes are therefore a
rule on the centre, not geometry: the plate has no cut-out, and a captured ball is held in its
hole below the plate.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from maze.constants import GRAVITY
from maze.geometry import Geometry
from maze.kinematics import rotation

_CONTACT_TOL = 1e-4  # m: a manifold point closer than this counts as touching
_CONTACT_NEAR = 1e-3  # m: a point this close counts if the ball's momentum shows a push
_TREE_ABOVE = 64  # boxes: beyond this a lookup tree beats a numpy pass over all of them


@dataclass
class BoardEvents:
    """What happened during one board step.

    Attributes:
        new_contacts: wall contacts (ball against a wall box) that began this step.
        impulse: summed normal impulse of the ball on the walls this step, N s.
        fell: the ball left the playing area or dropped below the plate (sticky).
        in_hole: the ball was captured by a hole (sticky; exclusive with ``fell``).
        on_goal: the ball centre is within ``goal_radius`` of the goal pad.
    """

    new_contacts: int = 0
    impulse: float = 0.0
    fell: bool = False
    in_hole: bool = False
    on_goal: bool = False


class WallContacts:
    """Counts the wall contacts that begin and the impulse the walls take.

    Args:
        boxes: ``(K, 4)`` wall boxes ``(cx, cy, half_x, half_y)``, board frame, metres.
        wall_link: the link of the board multibody that carries the walls.
        ball_mass: kg.
        dt: control period, s.
    """

    def __init__(self, boxes: np.ndarray, wall_link: int, ball_mass: float, dt: float) -> None:
        self.boxes = np.asarray(boxes, dtype=float)
        self.wall_link = int(wall_link)
        self.ball_mass = float(ball_mass)
        self.dt = float(dt)
        self.j_min = 0.1 * self.ball_mass * GRAVITY * self.dt  # N s: a tenth of the weight
        self.touching: frozenset = frozenset()
        self._tree = None
        if len(self.boxes) > _TREE_ABOVE:  # many boxes: an STR-tree finds the one touched
            import shapely

            b = self.boxes
            self._tree = shapely.STRtree(shapely.box(b[:, 0] - b[:, 2], b[:, 1] - b[:, 3],
                                                     b[:, 0] + b[:, 2], b[:, 1] + b[:, 3]))

    def reset(self) -> None:
        self.touching = frozenset()

    def box_index(self, world_point, tilt) -> int:
        """Which wall box a contact point (world frame) lies on."""
        qx, qy = -tilt[1], tilt[0]
        xy = rotation(qx, qy).T.dot(world_point)[:2]
        if self._tree is not None:
            import shapely

            return int(self._tree.query_nearest(shapely.Point(xy[0], xy[1]))[0])
        d = np.maximum(np.abs(xy - self.boxes[:, :2]) - self.boxes[:, 2:], 0.0)
        return int((d**2).sum(axis=1).argmin())

    def judge(self, points, vel_before, vel_after, tilt) -> tuple[int, float]:
        """New contacts and wall impulse of one step from its contact points.

        Args:
            points: ``getContactPoints(ball, board)`` of the step.
            vel_before: ``(3,)`` ball world velocity before the step, m/s.
            vel_after: ``(3,)`` after it.
            tilt: ``(2,)`` board tilt after it, rad.
        """
        (v1x, v1y, v1z), (v0x, v0y, v0z) = vel_after, vel_before
        dvx, dvy, dvz = v1x - v0x, v1y - v0y, v1z - v0z + GRAVITY * self.dt
        keys, normals, impulse = set(), [], 0.0
        for pt in points:
            if pt[4] != self.wall_link or pt[8] > _CONTACT_NEAR:
                continue
            n = pt[7]  # world frame, from the wall towards the ball
            j = self.ball_mass * (dvx * n[0] + dvy * n[1] + dvz * n[2])
            if pt[8] > _CONTACT_TOL and j < self.j_min:
                continue  # near, but it neither touches nor pushed the ball
            keys.add(self.box_index(pt[6], tilt))
            # One wall face counted once, even where it is made of two boxes.
            if all(abs(n[0] * m[0] + n[1] * m[1] + n[2] * m[2]) < 0.9 for m in normals):
                normals.append(n)
                impulse += max(j, pt[9] * self.dt)
        keys = frozenset(keys)
        new = len(keys - self.touching)
        self.touching = keys
        return new, impulse


class HoleRule:
    """Decides when the ball drops into a hole (see the module docstring).

    Args:
        geometry: the board.
        ball_radius: m; the ball counts as on the plate below 1.5 radii of height.
    """

    def __init__(self, geometry: Geometry, ball_radius: float) -> None:
        self.discs = np.asarray(geometry.holes, dtype=float).reshape(-1, 3)
        self.pits = np.asarray(geometry.pits, dtype=float).reshape(-1, 4)
        self.r2 = self.discs[:, 2] ** 2
        self.max_height = 1.5 * float(ball_radius)
        # Discs sorted by x as plain floats: a step looks only at those within the largest
        # radius of the ball's x (a bisection), not at every hole of the board.
        order = np.argsort(self.discs[:, 0], kind="stable")
        self._xs = self.discs[order, 0].tolist()
        self._sorted = [tuple(v) for v in self.discs[order].tolist()]
        self._reach = float(self.discs[:, 2].max()) if len(self.discs) else 0.0

    @property
    def any(self) -> bool:
        return bool(len(self.discs) or len(self.pits))

    def capture(self, x: float, y: float, z: float) -> tuple[float, float] | None:
        """Where the ball is held once it drops (a disc's centre, or its own point over a pit),
        or None while it does not drop (off every hole, or in the air)."""
        if z >= self.max_height:
            return None
        if self._xs:
            lo = bisect.bisect_left(self._xs, x - self._reach)
            hi = bisect.bisect_right(self._xs, x + self._reach)
            best, held = math.inf, None
            for hx, hy, hr in self._sorted[lo:hi]:  # the nearest disc, as before
                d2 = (hx - x) ** 2 + (hy - y) ** 2
                if d2 < best:
                    best, held = d2, (hx, hy, hr)
            if held is not None and best < held[2] * held[2]:
                return float(held[0]), float(held[1])
        if len(self.pits):
            p = self.pits
            inside = (p[:, 0] < x) & (x < p[:, 2]) & (p[:, 1] < y) & (y < p[:, 3])
            if inside.any():
                return float(x), float(y)
        return None


def off_board(geometry: Geometry, x: float, y: float, z: float) -> bool:
    """The ball left the playing area (over the frame) or is below the plate."""
    hw, hh = geometry.half
    return abs(x) > hw or abs(y) > hh or z < 0.0 or math.isnan(x)
