"""Perception: an overhead camera frame -> a metric maze, and the ball tracked in frames.

A layer of its own above the world (it imports :mod:`maze`, never the other way round; the old
name ``maze.vision`` still imports these same objects)::

    from vision import map_from_image, CameraObservation
    m_seen = map_from_image(frame, size=(0.276, 0.231))     # frame: (H, W, 3) uint8 RGB
    env = CameraObservation(gym.make("Labyrinth-v0", maze=m), camera=CameraConfig())

- :mod:`vision.reference`: the board's fiducial markers and the camera's projection;
- :mod:`vision.mapping`: :func:`map_from_image` (walls, holes, start and goal);
- :mod:`vision.rectangles`: masks -> few rectangles with sub-pixel edges;
- :mod:`vision.tracking`: ball detection, the Kalman filter, :class:`BallTracker`;
- :mod:`vision.wrapper`: :class:`CameraObservation`, the tracked ball in the observation.
"""

from vision.mapping import SeenBoard, map_from_file, map_from_image, see_board
from vision.reference import BoardNotFound, BoardView, locate_board
from vision.tracking import BallDetection, BallTracker, KalmanFilter, TrackState, detect_ball
from vision.wrapper import CameraObservation

__all__ = [
    "BallDetection",
    "BallTracker",
    "BoardNotFound",
    "BoardView",
    "CameraObservation",
    "KalmanFilter",
    "SeenBoard",
    "TrackState",
    "detect_ball",
    "locate_board",
    "map_from_file",
    "map_from_image",
    "see_board",
]
