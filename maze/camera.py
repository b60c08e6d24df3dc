"""The overhead camera: a picture of the board as PyBullet renders it (TinyRenderer, no display).

The camera looks straight down at the pivot from 1 m and frames the board with a 10 % margin.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

MAX_PIXELS = 4096  # per side: beyond this TinyRenderer's buffers fail


def check_size(width, height) -> tuple[int, int]:
    """``(width, height)`` as positive ints of at most :data:`MAX_PIXELS`.

    Raises:
        ValueError: naming the bad value (a negative or zero size aborts PyBullet's renderer).
    """
    out = []
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer | float) or (
                isinstance(v, float) and not v.is_integer()):
            raise ValueError(f"image {name} must be a whole number of pixels, got {v!r}")
        if not 1 <= int(v) <= MAX_PIXELS:
            raise ValueError(f"image {name} must be in [1, {MAX_PIXELS}] pixels, got {v!r}")
        out.append(int(v))
    return out[0], out[1]


class OverheadCamera:
    """Straight-down view of a board of ``size`` metres.

    Args:
        size: ``(width, height)`` of the playing area, metres.
        distance: camera height above the pivot, m.
        margin: share of the board's larger side added around it in the picture.
    """

    def __init__(self, size: tuple[float, float], distance: float = 1.0,
                 margin: float = 0.1) -> None:
        self.size = (float(size[0]), float(size[1]))
        self.distance = float(distance)
        self.margin = float(margin)
        self._view = self._projection = None

    def image(self, client, width: int = 128, height: int = 128) -> np.ndarray:
        """``(height, width, 3)`` uint8 RGB picture rendered by ``client``."""
        width, height = check_size(width, height)
        if self._view is None:
            w, h = self.size
            fov = 2 * math.degrees(math.atan((0.5 + self.margin / 2) * max(w, h) / self.distance))
            self._fov = fov
            self._view = client.computeViewMatrix([0, 0, self.distance], [0, 0, 0], [0, 1, 0])
        projection = client.computeProjectionMatrixFOV(self._fov, width / height, 0.1,
                                                       2 * self.distance)
        img = client.getCameraImage(width, height, self._view, projection,
                                    renderer=p.ER_TINY_RENDERER,
                                    flags=p.ER_NO_SEGMENTATION_MASK)[2]
        return np.asarray(img, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
