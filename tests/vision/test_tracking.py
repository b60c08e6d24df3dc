"""vision/tracking.py: the Kalman filter and the ball tracker on real renders."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from maze import Maze
from maze.board import Board
from maze.camera import CameraConfig, PerspectiveCamera
from tests.vision.conftest import MM, TRACK_CAMERA
from vision import BallTracker, KalmanFilter


# ---------------------------------------------------------------------------- the filter
def test_the_filter_follows_constant_acceleration():
    rng = np.random.default_rng(0)
    kf = KalmanFilter(jerk=1.0, noise=2e-4, jerk_alone=1.0)
    p0, v0, a = np.array([0.01, -0.02]), np.array([0.1, 0.05]), np.array([-0.3, 0.4])

    def truth(t):
        return p0 + v0 * t + a * t * t / 2

    kf.reset(truth(0.0), 0.0)
    times = np.cumsum(rng.choice([0.01, 0.02], size=90))
    for t in times:
        kf.predict(t)
        kf.update(truth(t) + rng.normal(0, 2e-4, 2))
    t = times[-1]
    before = kf.x.copy()
    p, v, acc = kf.at(t + 0.02)
    assert np.array_equal(kf.x, before)  # at() predicts without changing the filter
    assert np.linalg.norm(v - (v0 + a * (t + 0.02))) < 0.02
    assert np.linalg.norm(p - truth(t + 0.02)) < 3e-4
    assert np.linalg.norm(acc - a) < 0.1


def test_a_known_input_carries_the_prediction_through_the_latency():
    kf = KalmanFilter(noise=1e-4)
    u = np.array([0.5, -0.2])
    kf.reset((0.0, 0.0), 0.0)
    inputs = [(0.0, u)]
    for k in range(1, 31):
        t = k / 60
        kf.predict(t, inputs)
        kf.update(u * t * t / 2)
    later = 0.5 + 0.03
    p, v, acc = kf.at(later, inputs)
    assert np.linalg.norm(p - u * later**2 / 2) < 5e-5
    assert np.linalg.norm(v - u * later) < 2e-3
    # The input can change while the frame is in flight.
    u2 = np.array([-0.5, 0.0])
    p2, _, _ = kf.at(later, [*inputs, (0.51, u2)])
    t1 = 0.51
    expect = u * t1**2 / 2 + u * t1 * (later - t1) + u2 * (later - t1) ** 2 / 2
    assert np.linalg.norm(p2 - expect) < 5e-5


def test_bad_filter_arguments():
    with pytest.raises(ValueError, match="jerk"):
        KalmanFilter(jerk=0.0)
    with pytest.raises(ValueError, match="noise"):
        KalmanFilter(noise=float("nan"))


# ---------------------------------------------------------------------------- the tracker
def _roll(m: Maze, camera: dict, steps: int = 150, use_tilt: bool = True, spoil=None):
    """Roll the ball under a changing tilt and track it in the camera's frames (each passed
    through ``spoil`` if given). Returns the tracker, per-step errors of the estimate
    (position m, velocity m/s) and per frame the detection's error (m; None when lost)."""
    b = Board(m, camera=CameraConfig(**camera))
    b.reset((-0.03, -0.05))
    cam: PerspectiveCamera = b.camera
    tracker = BallTracker(m.size_m, b.ball.radius, b.wall_height)
    gain = 9.81 / 1.4
    cam.reset(0.0)
    tilts, truths, pos_err, vel_err, det_err = {}, {}, [], [], []
    for k in range(steps):
        t = k * b.dt
        tilts[k], truths[k] = b.tilt(), b.ball_position()
        if use_tilt:
            tracker.control(t, gain * np.sin(tilts[k]))
        for f in cam.step(t, b):
            at = round(f.exposure_time / b.dt)
            img = f.image if spoil is None else spoil(f.image)
            det = tracker.update(img, f.exposure_time, tilts[at] if use_tilt else None)
            det_err.append(None if det is None else np.linalg.norm(det.position - truths[at]))
        if tracker.started and k > 10:
            est = tracker.estimate(t)
            pos_err.append(np.linalg.norm(est.position - truths[k]))
            vel_err.append(np.linalg.norm(est.velocity - b.ball_velocity()))
        b.set_command((0.08 * math.cos(k / 25), 0.08 * math.cos(k / 31)))  # 0.15 m/s at most
        b.step()
    b.close()
    return tracker, np.array(pos_err), np.array(vel_err), det_err


@pytest.mark.parametrize("use_tilt", [True, False])
def test_the_tracker_follows_a_rolling_ball(use_tilt):
    """On open floor (a bounce off a wall is a jump no filter foresees within the latency)."""
    floor = Maze.from_geometry((0.276, 0.231), holes=[(0.1, 0.08, 0.0072)], name="floor")
    tracker, pos, vel, _ = _roll(floor, TRACK_CAMERA, use_tilt=use_tilt)
    assert tracker.frames >= 85 and tracker.lost == 0
    assert np.median(pos) < 1 * MM and np.percentile(pos, 99) < 3 * MM
    assert np.median(vel) < (0.02 if use_tilt else 0.04)
    assert np.max(vel) < 0.25


def test_over_exposed_and_blank_frames_are_lost_frames(strips):
    count = [0]

    def spoil(img):
        count[0] += 1
        if 40 <= count[0] < 50:
            return np.clip(img.astype(float) * 4, 0, 255).astype(np.uint8)
        if 50 <= count[0] < 55:
            return np.full_like(img, 200)
        return img

    tracker, pos, _, dets = _roll(strips, TRACK_CAMERA, spoil=spoil)
    lost = [i for i, d in enumerate(dets) if d is None]
    assert lost == list(range(39, 54)) and tracker.lost == 15
    assert np.median(pos) < 1 * MM  # predicted through the gap, found again after it
    assert max(d for d in dets if d is not None) < 2 * MM


def test_a_blurred_frame_is_lost_or_right(strips):
    tracker, _, _, dets = _roll(strips, TRACK_CAMERA, steps=80,
                                spoil=lambda img: cv2.GaussianBlur(img, (0, 0), 2.5))
    seen = [d for d in dets if d is not None]
    assert tracker.lost + len(seen) == tracker.frames == len(dets)
    assert max(seen) < 2 * MM  # never a wrong position, however blurred


def test_a_ball_in_a_hole_is_lost():
    m = Maze.from_geometry((0.2, 0.16), holes=[(0.03, 0.0, 0.0075)], start=(-0.05, 0.0),
                           name="one-hole")
    b = Board(m, camera=CameraConfig(**TRACK_CAMERA))
    b.reset((0.02, 0.0), tilt=(0.08, 0.0))
    tracker = BallTracker(m.size_m, b.ball.radius, b.wall_height)
    assert tracker.update(b.camera_image(), 0.0, b.tilt()) is not None
    for _ in range(60):
        b.step()
    assert b.step().in_hole
    assert tracker.update(b.camera_image(), 0.6, b.tilt()) is None
    assert tracker.lost == 1 and tracker.estimate(0.6).since_seen == pytest.approx(0.6)
    b.close()


