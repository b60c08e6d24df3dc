"""The cameras of maze/camera.py on real PyBullet renders: projection, lens, noise, clock."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from maze import Maze
from maze.board import Board
from maze.camera import (
    CameraConfig,
    OverheadCamera,
    PerspectiveCamera,
    fiducials,
)
from vision.reference import find_markers, marker_mask
from vision.tracking import board_pose


@pytest.fixture(scope="module")
def board_maze() -> Maze:
    return Maze.from_geometry(
        (0.276, 0.231), walls=[(-0.1, -0.1155, -0.0955, 0.06), (0.02, -0.08, 0.0245, 0.04)],
        holes=[(0.06, 0.05, 0.0072), (-0.05, -0.06, 0.0075)], start=(-0.12, -0.1),
        goal=(0.12, 0.1), name="camera-test")


def _markers(img: np.ndarray) -> np.ndarray:
    """``(8, 2)`` plain centroids of the marker patches (the pixels of each patch's colour)."""
    uv, _ = find_markers(img)
    assert np.isfinite(uv).all(), "every marker is seen"
    ok, _ = marker_mask(cv2.cvtColor(img, cv2.COLOR_RGB2HSV))
    n, labels, _, cents = cv2.connectedComponentsWithStats(ok.astype(np.uint8), 4)
    d = np.linalg.norm(uv[:, None] - cents[None, 1:], axis=2)
    return cents[1 + d.argmin(axis=1)]


@pytest.mark.parametrize(("field", "value"), [
    ("width", 0), ("fps", 0.0), ("tilt_deg", 75.0), ("supersample", 9), ("noise", -1.0),
    ("distortion", (0.1,)), ("exposure", 0.0), ("seed", 1.5), ("aim", (0.0,)),
])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        CameraConfig(**{field: value})


def test_config_from_a_dict_refuses_unknown_fields():
    assert CameraConfig.of({"fps": 30.0}).period == pytest.approx(1 / 30)
    assert CameraConfig.of({"fps": 30.0}).delay == pytest.approx(1 / 30)  # one frame late
    with pytest.raises(ValueError, match="unknown camera field.*focus"):
        CameraConfig.of({"focus": 1.0})


def test_the_straight_down_picture_stays_the_default(board_maze):
    with Board(board_maze) as b:
        assert isinstance(b.camera, OverheadCamera)
        assert b.camera_image().shape == (128, 128, 3)
        assert b.camera_image(64, 32).shape == (32, 64, 3)


def test_markers_render_where_the_camera_model_projects_them(board_maze):
    """Pins the TinyRenderer's pixel convention: K describes the rendered picture."""
    cfg = CameraConfig(width=640, height=480, noise=0.0, supersample=2)
    with Board(board_maze, camera=cfg) as b:
        b.reset((0.0, 0.0))
        img = b.camera_image()
        cam = b.camera
        assert img.shape == (480, 640, 3)
        err = _markers(img) - cam.project(cam.markers.points)
    # No bias (half a pixel off would be a wrong pixel convention), centroids within half.
    assert np.linalg.norm(err.mean(axis=0)) < 0.15
    assert np.linalg.norm(err, axis=1).max() < 0.5


def test_the_camera_is_tilted_and_off_centre(board_maze):
    cam = PerspectiveCamera(board_maze.size_m, CameraConfig(tilt_deg=10.0, azimuth_deg=-90.0))
    axis = cam.R[2]  # optical axis in the world
    assert math.degrees(math.acos(-axis[2])) == pytest.approx(10.0, abs=1e-6)
    assert cam.position[1] < -0.05 and cam.position[2] > 0.3  # above, towards -y
    # The board with its markers spans the requested share of the image.
    uv = cam.project(cam._outline())
    span = max(np.ptp(uv[:, 0]) / cam.config.width, np.ptp(uv[:, 1]) / cam.config.height)
    assert 0.8 < span <= 0.93


def test_the_boards_tilt_is_in_the_picture(board_maze):
    cfg = CameraConfig(width=640, height=480, noise=0.0, supersample=2)
    tilt = (math.radians(6.0), math.radians(-4.0))
    with Board(board_maze, camera=cfg) as b:
        b.reset((0.0, 0.0))
        flat = _markers(b.camera_image())
        b.reset((0.0, 0.0), tilt=tilt)
        tilted = _markers(b.camera_image())
        pts = b.camera.markers.points
        world = (board_pose(tilt) @ np.column_stack([pts, np.ones(8)]).T).T[:, :3]
        expected = b.camera.project(world)
    assert np.linalg.norm(tilted - flat, axis=1).min() > 2.0  # the plate moved in the image
    assert np.linalg.norm(tilted - expected, axis=1).max() < 0.5
    assert np.linalg.norm((tilted - expected).mean(axis=0)) < 0.15


def test_lens_distortion_follows_opencvs_model(board_maze):
    k1 = -0.15
    cfg = CameraConfig(width=640, height=480, noise=0.0, supersample=2,
                       distortion=(k1, 0.0, 0.0, 0.0, 0.0))
    with Board(board_maze, camera=cfg) as b:
        b.reset((0.0, 0.0))
        seen = _markers(b.camera_image())
        cam = b.camera
        ideal = cv2.projectPoints(cam.markers.points, cv2.Rodrigues(cam.R)[0], cam.t, cam.K,
                                  np.zeros(5))[0].reshape(-1, 2)
        distorted = cam.project(cam.markers.points)
    assert np.linalg.norm(distorted - ideal, axis=1).max() > 5.0  # barrel: corners pulled in
    assert np.linalg.norm(seen - distorted, axis=1).max() < 0.5
    assert np.linalg.norm((seen - distorted).mean(axis=0)) < 0.15


def test_noise_is_seeded_and_of_the_configured_size(board_maze):
    def frame(**kw):
        with Board(board_maze, camera=CameraConfig(width=320, height=240, **kw)) as b:
            b.reset((0.0, 0.0))
            return b.camera_image().astype(float)

    clean = frame(noise=0.0)
    a, a2, c = frame(noise=4.0, seed=3), frame(noise=4.0, seed=3), frame(noise=4.0, seed=4)
    assert np.array_equal(a, a2)
    assert not np.array_equal(a, c)
    unclipped = (clean > 20) & (clean < 235)
    assert np.std((a - clean)[unclipped]) == pytest.approx(4.0, rel=0.1)


def test_over_exposure_clips_and_blur_softens(board_maze):
    with Board(board_maze, camera=CameraConfig(width=320, height=240, exposure=3.0)) as b:
        b.reset((0.0, 0.0))
        img = b.camera_image()
    assert (img.max(axis=2) >= 254).mean() > 0.5
    with Board(board_maze, camera=CameraConfig(width=320, height=240, noise=0.0)) as b:
        b.reset((0.0, 0.0))
        sharp = b.camera_image().astype(float)
        b.camera = PerspectiveCamera(board_maze.size_m, b.camera.config.with_(blur=2.0))
        soft = b.camera_image().astype(float)
    steepest = [np.percentile(np.abs(np.diff(x, axis=1)), 99.5) for x in (sharp, soft)]
    assert steepest[1] < 0.5 * steepest[0]


def test_frames_come_at_the_rate_and_latency_set(board_maze):
    cfg = CameraConfig(width=64, height=48, fps=60.0)
    with Board(board_maze, camera=cfg) as b:
        b.reset((0.0, 0.0))
        cam = b.camera
        cam.reset(0.0)
        frames = []
        for k in range(1, 101):  # 1 s of 10 ms steps
            b.step()
            t = k * b.dt
            for f in cam.step(t, b):
                assert f.delivery_time <= t + 1e-9  # never before it is due
                frames.append((f, t))
    exposures = np.array([f.exposure_time for f, _ in frames])
    # Exposed on the step grid at or after each k / 60 s; 60 per second on average.
    assert len(frames) == 59  # the 60th, exposed at 1.0 s, is still in flight
    assert np.all(np.diff(exposures) > 0)
    assert np.diff(exposures).mean() == pytest.approx(1 / 60, rel=0.03)
    late = np.array([t - f.exposure_time for f, t in frames])
    assert late.min() >= 1 / 60 - 1e-9 and late.max() < 1 / 60 + 0.01 + 1e-9
    assert [f.index for f, _ in frames] == list(range(len(frames)))


def test_a_drawn_hole_has_the_holes_area(board_maze):
    """Pins how the TinyRenderer draws a cylinder (a 16-gon 1 mm outside its radius): the
    board draws each hole so that its picture has the hole's area."""
    cfg = CameraConfig(width=800, height=800, fov_deg=3.0, tilt_deg=0.0, roll_deg=0.0,
                       aim=(0.06, 0.05), distance=0.7, noise=0.0, supersample=2)
    with Board(board_maze, camera=cfg) as b:
        b.reset((-0.12, 0.1))
        img = b.camera_image()
        scale = b.camera.K[0, 0] / b.camera.distance  # pixels per metre on the plate
    dark = img.max(axis=2) < 60
    n, labels, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8))
    biggest = 1 + int(np.argmax(stats[1:, 4]))
    radius = math.sqrt(stats[biggest, 4] / math.pi) / scale
    assert radius == pytest.approx(0.0072, rel=0.01)


def test_fiducials_sit_outside_the_playing_area():
    f = fiducials((0.276, 0.231), 0.012)
    assert f.points.shape == (8, 3)
    assert (np.abs(f.points[:, 0]) > 0.138).all() and (np.abs(f.points[:, 1]) > 0.1155).all()
    assert np.allclose(f.points[:4, 2], 0.012) and np.allclose(f.points[4:, 2], 0.0)
    assert (f.corner[:4] == np.arange(4)).all() and (f.corner[4:] == np.arange(4)).all()
