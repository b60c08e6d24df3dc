"""vision/reference.py: the markers and the camera's projection of the board."""

from __future__ import annotations

import numpy as np
import pytest

from tests.vision.conftest import MAP_CAMERA, POSES, render
from vision.reference import BoardNotFound, locate_board


def test_the_projection_from_the_markers_is_the_camera_s(strips):
    img, board = render(strips, {**MAP_CAMERA, **POSES["from +x+y"]})
    view = locate_board(img, strips.size_m)
    assert view.full and view.rms < 0.2
    # Board points at the plate's and the tops' heights land where the true camera puts them
    # (the board is level here, so its frame is the world's).
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.13, 0.13, 50), rng.uniform(-0.11, 0.11, 50),
                           rng.choice([0.0, 0.012], 50)])
    err = np.linalg.norm(view.project(pts) - board.camera.project(pts), axis=1)
    assert err.max() < 0.25


def test_a_board_cut_off_is_named(strips, frames):
    img = frames["from -y"][0]
    with pytest.raises(BoardNotFound, match="cut off at the image's edge"):
        locate_board(np.ascontiguousarray(img[:, : int(img.shape[1] * 0.7)]), strips.size_m)
    with pytest.raises(BoardNotFound, match="no board in the image"):
        locate_board(np.full_like(img, 128), strips.size_m)
