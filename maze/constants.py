"""Physical constants and the defaults every part shares (one owner for each).

Sizes are in metres, times in seconds, accelerations in m/s^2.
"""

from __future__ import annotations

GRAVITY = 9.81  # m/s^2
STEEL_BALL_RADIUS = 0.00635  # m: the classic labyrinth ball, 1/2 inch (12.7 mm diameter)
STEEL_BALL_DIAMETER = 2.0 * STEEL_BALL_RADIUS  # m: the unit of corridor widths ("D")
DEFAULT_MARGIN = 0.001  # m: what a plan keeps beyond the ball's radius from walls
DEFAULT_HOLE_CLEARANCE = 0.001  # m: what a plan keeps outside a hole's edge
FRAME_THICKNESS = 0.01  # m: the board's frame around the playing area (physics and pictures)
MIN_WALL = 0.004  # m: walls at least this thick (more than a physics step's travel)
CONTROL_DT = 0.01  # s: one env step
