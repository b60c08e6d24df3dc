"""The balls a board can carry: their physical properties and the built-in presets.

A ball is a sphere in PyBullet with its own mass, radius, friction, restitution, damping and
moment of inertia; the board's surfaces have friction 1, no rolling or spinning friction and
restitution 1, so Bullet's combination rules (products and sums) make a ball's values the
effective ball-board values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from maze.geometry import STEEL_BALL_RADIUS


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


def sphere_mass(radius: float, density: float) -> float:
    """Mass of a solid sphere, kg, from its radius (m) and density (kg/m^3)."""
    return density * 4.0 / 3.0 * math.pi * radius**3


BALLS: dict[str, BallSpec] = {
    # The classic labyrinth ball: 1/2 inch chrome steel (7850 kg/m^3).
    "steel": BallSpec(mass=sphere_mass(STEEL_BALL_RADIUS, 7850.0), radius=STEEL_BALL_RADIUS,
                      restitution=0.3),
    # A 16 mm glass marble (2500 kg/m^3), a little bouncier.
    "glass": BallSpec(mass=sphere_mass(0.008, 2500.0), radius=0.008, restitution=0.5),
    # An 18 mm wooden bead (700 kg/m^3): rougher and slower.
    "wood": BallSpec(
        mass=sphere_mass(0.009, 700.0), radius=0.009, lateral_friction=0.5,
        rolling_friction=1e-4, restitution=0.4,
    ),
    # An 18 mm air-filled shell of 0.3 g: drag = rho_air * C_d * pi * r^2 / 2 with C_d = 0.47.
    "balloon": BallSpec(
        mass=0.0003, radius=0.009, lateral_friction=0.5, restitution=0.6,
        drag=0.5 * 1.2 * 0.47 * math.pi * 0.009**2, inertia_factor=2.0 / 3.0,
    ),
}


def ball_spec(ball: str | BallSpec) -> BallSpec:
    """A preset by name (:data:`BALLS`) or a :class:`BallSpec` as is.

    Raises:
        ValueError: an unknown preset name (the known ones listed).
    """
    if isinstance(ball, BallSpec):
        return ball
    if not isinstance(ball, str) or ball not in BALLS:
        raise ValueError(f"unknown ball preset {ball!r}; known: {', '.join(BALLS)}")
    return BALLS[ball]
