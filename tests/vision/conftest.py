"""Shared frames of the vision tests: real, seeded PyBullet renders of a board of strips."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from maze import Maze
from maze.board import Board
from maze.camera import CameraConfig

MM = 1e-3
MAP_CAMERA = {"width": 960, "height": 720, "supersample": 2}
TRACK_CAMERA = {"width": 320, "height": 240}
POSES = {
    "from -y": {"tilt_deg": 6.0, "azimuth_deg": -100.0, "roll_deg": 1.0},
    "from +x+y": {"tilt_deg": 10.0, "azimuth_deg": 30.0, "roll_deg": -2.0,
                  "aim": (-0.008, 0.005)},
}
LENS = {"tilt_deg": 8.0, "azimuth_deg": 100.0, "fov_deg": 45.0,
        "distortion": (-0.12, 0.03, 0.0, 0.0, 0.0)}


def strips_board() -> Maze:
    """A board like a wooden labyrinth: 4.5 mm strips, holes of 7-7.5 mm, some near walls."""
    walls = [(-100, -115.5, -95.5, 60), (-60, -20, -55.5, 115.5), (-60, -20, 20, -15.5),
             (20, -80, 24.5, 40), (60, 20, 138, 24.5), (60, -115.5, 64.5, -40),
             (90, -60, 94.5, 20), (-138, 70, -100, 74.5), (-30, 60, 40, 64.5)]
    holes = [(-120, 40, 7.2), (-78, -90, 7.0), (-80, 90, 7.5), (0, -50, 7.2), (40, 80, 7.2),
             (110, -10, 7.2), (76, -95, 7.0), (-30, 20, 7.3), (115, 60, 7.1), (-10, 90, 7.2)]
    return Maze.from_geometry((0.276, 0.231), [[v * MM for v in w] for w in walls],
                              [[v * MM for v in h] for h in holes], start=(-0.12, -0.1),
                              goal=(0.12, 0.1), name="strips")


@pytest.fixture(scope="module")
def strips() -> Maze:
    return strips_board()


def render(m: Maze, camera: dict, ball=None, tilt=(0.0, 0.0)) -> tuple[np.ndarray, Board]:
    """A frame of ``m`` through ``camera`` (the ball at ``ball`` or the start, the goal pad on
    the goal); returns the frame and the closed board (its camera and geometry stay usable)."""
    b = Board(m, camera=CameraConfig(**camera))
    b.reset(b.rest_point() if ball is None else ball, tilt=tilt, goal_xy=m.goal_xy)
    img = b.camera_image()
    b.close()
    return img, b


@pytest.fixture(scope="module")
def frames(strips) -> dict:
    out = {name: render(strips, {**MAP_CAMERA, **pose}) for name, pose in POSES.items()}
    out["lens"] = render(strips, {**MAP_CAMERA, **LENS})
    out["holes"] = render(Maze.named("holes"), {**MAP_CAMERA, **POSES["from -y"]})
    return out


def wall_iou(a: np.ndarray, b: np.ndarray) -> float:
    ua = shapely.union_all(shapely.box(*np.asarray(a).T))
    ub = shapely.union_all(shapely.box(*np.asarray(b).T))
    return ua.intersection(ub).area / ua.union(ub).area


def nearest(true: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """For each true row, the seen row with the nearest first two columns."""
    d = np.linalg.norm(true[:, None, :2] - seen[None, :, :2], axis=2)
    return seen[d.argmin(axis=1)]


