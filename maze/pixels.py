"""Pixels in: ``LabyrinthPixels-v0``, the goal env whose observation is the camera's picture.

For end-to-end visual RL. The observation is a float-free dict, HER-ready like the state env's:

- ``observation``: the last ``frames`` pictures of the board's camera
  (:meth:`maze.board.Board.camera_image`: the straight-down picture by default, or a
  ``board_kwargs={"camera": ...}`` perspective camera), ``(height, width, 3 * frames)`` uint8,
  oldest first along the channels (one picture shows where the ball is, two show how it
  moves); the goal pad is drawn in every picture;
- ``achieved_goal``, ``desired_goal``: the ball's and the goal's ``(x, y)``, metres, float32,
  as in ``Labyrinth-v0`` (rewards and hindsight relabelling use them; a policy may ignore
  ``achieved_goal`` to see the ball only in pixels).

Everything else (actions, rewards sparse or dense, success, truncation, reset options) is
``Labyrinth-v0``'s. Pictures are rendered every step, so a step costs a render: at 64 x 64 the
TinyRenderer draws about 1 500 frames a second (PHYSICS.md), ``python -m experiments.bench sim``
measures the env's steps per second.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from maze.camera import check_image_size
from maze.env import LabyrinthEnv

DEFAULT_SIZE = (64, 64)  # (width, height) pixels: small, as visual RL uses them


class LabyrinthPixelsEnv(LabyrinthEnv):
    """Start to goal from camera pictures (``LabyrinthPixels-v0``): visual RL on the board.

    Args:
        image_size: ``(width, height)`` of the pictures, pixels.
        frames: pictures stacked along the channels (1 to 8).
        **kwargs: as :class:`maze.env.LabyrinthEnv` (``include_map`` is refused: the picture
            shows the board).
    """

    def __init__(self, image_size: tuple[int, int] = DEFAULT_SIZE, frames: int = 2,
                 **kwargs) -> None:
        if kwargs.get("include_map"):
            raise ValueError("LabyrinthPixels-v0: include_map is not used (the picture shows "
                             "the board); leave it out")
        self.image_size = check_image_size("image_size", image_size)
        if isinstance(frames, bool) or not isinstance(frames, int | np.integer) or \
                not 1 <= frames <= 8:
            raise ValueError(f"frames must be an integer from 1 to 8, got {frames!r}")
        self.frames = int(frames)
        super().__init__(**kwargs)
        w, h = self.image_size
        self._stack = np.zeros((h, w, 3 * self.frames), dtype=np.uint8)
        self.observation_space = spaces.Dict({
            "observation": spaces.Box(0, 255, shape=self._stack.shape, dtype=np.uint8),
            "achieved_goal": self.observation_space["achieved_goal"],
            "desired_goal": self.observation_space["desired_goal"],
        })
        self._fresh = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._fresh = True
        return super().reset(seed=seed, options=options)

    def _obs(self) -> dict[str, np.ndarray]:
        obs = super()._obs()
        frame = self.board.camera_image(*self.image_size)
        if self._fresh:  # a new episode: every slot holds the first picture
            self._stack[:] = np.tile(frame, (1, 1, self.frames))
            self._fresh = False
        else:
            self._stack[:, :, :-3] = self._stack[:, :, 3:]
            self._stack[:, :, -3:] = frame
        obs["observation"] = self._stack.copy()
        return obs
