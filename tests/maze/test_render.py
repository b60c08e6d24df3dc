"""Pictures: layout PNGs with overlays, camera frames and episode videos."""

import cv2
import imageio.v2 as imageio
import numpy as np
import pytest

from maze import Maze
from maze.render import FRAME_SHARE, layout_png, write_video


def _pixel_of(img, maze, xy):
    """Pixel (row, col) of world point xy in a PNG that shows exactly the board and its frame."""
    h, w = img.shape[:2]
    f = FRAME_SHARE * max(maze.size_m)
    W, H = maze.size_m[0] + 2 * f, maze.size_m[1] + 2 * f
    return int((H / 2 - xy[1]) / H * h), int((xy[0] + W / 2) / W * w)


def test_layout_png_marks_start_red_goal_green_and_overlays(tmp_path):
    m = Maze.named("classic")
    path = layout_png(m, tmp_path / "board.png",
                      overlays=[{"kind": "polyline", "data": m.cell_to_world([(1, 1), (1, 4)]),
                                 "color": "#0000ff", "lw": 3}])
    img = cv2.imread(str(path))[..., ::-1]  # RGB
    # Crop to the axes: find the board's bounding box from the wall colour.
    wall = np.all(np.abs(img.astype(int) - (59, 47, 47)) < 12, axis=-1)
    rows = np.where(wall.sum(1) > 20)[0]  # many wall pixels: the board, not anti-aliased text
    cols = np.where(wall.sum(0) > 20)[0]
    board = img[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    r, c = _pixel_of(board, m, m.cell_to_world(m.start))
    red = board[r - 2 : r + 3, c - 2 : c + 3].reshape(-1, 3).mean(0)
    assert red[0] > 150 and red[1] < 100, red
    r, c = _pixel_of(board, m, m.cell_to_world(m.goal))
    green = board[r - 2 : r + 3, c - 2 : c + 3].reshape(-1, 3).mean(0)
    assert green[1] > 120 and green[0] < 120, green
    r, c = _pixel_of(board, m, m.cell_to_world((1, 3)))
    blue = board[r - 1 : r + 2, c - 1 : c + 2].reshape(-1, 3).mean(0)
    assert blue[2] > 150 and blue[0] < 100, blue
    r, c = _pixel_of(board, m, m.cell_to_world((0, 7)))
    assert np.abs(board[r, c].astype(int) - (59, 47, 47)).max() < 12  # a wall cell


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_video_writer_round_trip(tmp_path, suffix):
    frames = [np.full((33, 48, 3), 20 * i, np.uint8) for i in range(6)]
    path = write_video(frames, tmp_path / f"ep{suffix}", fps=10)
    back = imageio.mimread(path) if suffix == ".gif" else [f for f in imageio.get_reader(path)]
    assert len(back) == 6
    assert abs(int(np.asarray(back[-1])[..., :3].mean()) - 100) < 8
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "none.mp4")
    with pytest.raises(ValueError, match="unknown video format"):
        write_video(frames, tmp_path / "ep.avi")
