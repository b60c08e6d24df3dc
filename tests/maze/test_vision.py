"""Seeing the board (maze/vision): the map and the tracker on real, seeded PyBullet renders."""

from __future__ import annotations

import logging
import math

import cv2
import gymnasium as gym
import numpy as np
import pytest
import shapely

import maze as _maze  # noqa: F401  (registers the env ids)
from maze import LayoutError, Maze
from maze.board import Board
from maze.camera import CameraConfig, PerspectiveCamera
from maze.vision import (
    BallTracker,
    BoardNotFound,
    CameraObservation,
    KalmanFilter,
    map_from_file,
    map_from_image,
    see_board,
)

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


def _strips() -> Maze:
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
    return _strips()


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


# ---------------------------------------------------------------------------- the map
@pytest.mark.parametrize("pose", list(POSES))
def test_map_of_a_board_of_strips_and_round_holes(strips, frames, pose):
    img, board = frames[pose]
    seen = map_from_image(img, strips.size_m)
    g, s = strips.geometry, seen.geometry
    assert seen.is_board and seen.size_m == strips.size_m
    assert wall_iou(g.walls, s.walls) >= 0.97
    assert len(s.walls) <= len(g.walls) + 3  # few rectangles, not a pixel staircase
    assert len(s.holes) == len(g.holes) and len(s.pits) == 0  # every hole, no phantom
    match = nearest(g.holes, s.holes)
    assert np.linalg.norm(match[:, :2] - g.holes[:, :2], axis=1).max() < 1 * MM
    assert np.abs(match[:, 2] - g.holes[:, 2]).max() < 0.5 * MM
    # The ball is the start, the green pad the goal.
    assert np.linalg.norm(seen.start_xy - board.rest_point()) < 1.5 * MM
    assert np.linalg.norm(seen.goal_xy - strips.goal_xy) < 2 * MM


def test_map_of_a_grid_layout_with_square_holes(frames):
    true = Maze.named("holes")
    seen = map_from_image(frames["holes"][0], true.size_m)
    g, s = true.geometry, seen.geometry
    assert wall_iou(g.walls, s.walls) >= 0.97
    assert len(s.holes) == 0 and len(s.pits) == len(g.pits) == 5
    tc, sc = ((p[:, :2] + p[:, 2:]) / 2 for p in (g.pits, s.pits))
    j = np.linalg.norm(tc[:, None] - sc[None], axis=2).argmin(axis=1)
    assert np.linalg.norm(sc[j] - tc, axis=1).max() < 1 * MM
    half_true, half_seen = (g.pits[:, 2:] - g.pits[:, :2]) / 2, (s.pits[j, 2:] - s.pits[j, :2]) / 2
    assert np.abs(half_seen - half_true).max() < 0.5 * MM


def test_plans_on_the_seen_map_hold_on_the_true_board(strips, frames):
    import planners

    seen = map_from_image(frames["from -y"][0], strips.size_m)
    r = 0.00635
    graph = planners.build("convex", seen, clearance=r + MM, seed=0)
    pts = strips.geometry.sample_fits(np.random.default_rng(0), 40, r + MM, MM)
    planned = 0
    for a, b in zip(pts[0::2], pts[1::2], strict=True):
        try:
            path = graph.plan(a, b)
        except planners.NoPath:
            continue
        planned += 1
        assert strips.geometry.segment_clear(path[:-1], path[1:], r, 0.0).all()
    assert planned >= 10


def test_a_lens_is_undone_with_its_calibration_and_refused_without(strips, frames):
    img, board = frames["lens"]
    with pytest.raises(BoardNotFound, match="lens distortion not corrected"):
        map_from_image(img, strips.size_m)
    seen = map_from_image(img, strips.size_m, calibration=board.camera.calibration())
    assert wall_iou(strips.geometry.walls, seen.geometry.walls) >= 0.97
    assert len(seen.geometry.holes) == len(strips.geometry.holes)


def test_the_map_is_deterministic(strips):
    a, _ = render(strips, {**TRACK_CAMERA, "width": 640, "height": 480, "seed": 7})
    b, _ = render(strips, {**TRACK_CAMERA, "width": 640, "height": 480, "seed": 7})
    assert np.array_equal(a, b)
    m1, m2 = (map_from_image(x, strips.size_m).geometry for x in (a, a.copy()))
    assert np.array_equal(m1.walls, m2.walls) and np.array_equal(m1.holes, m2.holes)


def test_the_straight_down_render_maps_with_its_frame_markers_only(caplog):
    """env.render() (the straight-down picture) does not see the plate's markers: the map still
    comes, from the frame's four, with a warning that heights are not told apart."""
    true = Maze.named("classic")
    env = gym.make("Labyrinth-v0", maze=true, render_mode="rgb_array", render_size=(512, 512))
    env.reset(seed=0)
    frame = env.render()
    env.close()
    with caplog.at_level(logging.WARNING, logger="maze.vision.reference"):
        seen = map_from_image(frame, true.size_m)
    assert "only the frame's markers" in caplog.text
    assert wall_iou(true.geometry.walls, seen.geometry.walls) >= 0.97


def test_a_file_is_mapped_and_a_bad_one_refused(strips, frames, tmp_path):
    path = tmp_path / "board.png"
    cv2.imwrite(str(path), frames["from -y"][0][:, :, ::-1])
    seen = map_from_file(path, strips.size_m)
    assert seen.name == "board"
    assert wall_iou(strips.geometry.walls, seen.geometry.walls) >= 0.97
    (tmp_path / "notes.png").write_text("not an image")
    with pytest.raises(LayoutError, match="not an image file"):
        map_from_file(tmp_path / "notes.png", strips.size_m)


# ---------------------------------------------------------------------------- bad input
def _cut(img):
    return np.ascontiguousarray(img[:, : int(img.shape[1] * 0.7)])


@pytest.mark.parametrize(("spoil", "match"), [
    (lambda img: np.full_like(img, 128), "no board in the image"),
    (lambda img: np.random.default_rng(0).integers(0, 256, img.shape, dtype=np.uint8),
     "no board in the image"),
    (_cut, "cut off at the image's edge"),
    (lambda img: cv2.GaussianBlur(img, (0, 0), 3.0), "blurred"),
    (lambda img: np.clip(img.astype(float) * 2.5, 0, 255).astype(np.uint8), "over-exposed"),
    (lambda img: (img * 0.12).astype(np.uint8), "under-exposed|no board"),
])
def test_bad_frames_are_refused_saying_why(strips, frames, spoil, match):
    with pytest.raises(BoardNotFound, match=match):
        map_from_image(spoil(frames["from -y"][0]), strips.size_m)


def test_a_wrong_size_is_refused(strips, frames):
    with pytest.raises(BoardNotFound, match="wrong size|fit no single camera"):
        map_from_image(frames["from -y"][0], (0.26, 0.231))


@pytest.mark.parametrize(("image", "match"), [
    ([[0, 0, 0]], "uint8 RGB array"), (np.zeros((64, 64), np.uint8), "shape"),
    (np.zeros((64, 64, 3), np.float32), "dtype"),
])
def test_a_bad_image_argument_is_refused(image, match):
    with pytest.raises(ValueError, match=match):
        map_from_image(image, (0.276, 0.231))


def test_see_board_keeps_its_working(strips, frames):
    seen = see_board(frames["from -y"][0], strips.size_m)
    assert seen.footprint.shape == seen.dark.shape == seen.raster.shape
    assert seen.rectified.shape == (*seen.raster.shape, 3)
    assert seen.notes["marker_rms_px"] < 0.2 and seen.view.full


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


# ---------------------------------------------------------------------------- the wrapper
def test_the_camera_observation_keeps_the_env_layout(strips):
    from controllers import read_state

    inner = gym.make("Labyrinth-v0", maze=strips)
    env = CameraObservation(inner, camera=TRACK_CAMERA)
    assert env.observation_space == inner.observation_space
    obs, info = env.reset(seed=0)
    assert obs["observation"].dtype == np.float32 and obs["observation"].shape == (16,)
    errs = []
    for _ in range(60):
        obs, _, terminated, truncated, info = env.step(np.array([0.6, 0.3], np.float32))
        base = env.unwrapped
        v = info["vision"]
        # Tilts are the encoders' (untouched); the positions are the tracked ball's.
        assert np.allclose(obs["observation"][8:16].reshape(4, 2)[-1], base.board.tilt(),
                           atol=1e-6)
        assert np.array_equal(obs["achieved_goal"], obs["observation"][6:8])
        state = read_state(obs["observation"], base.dt)
        assert np.allclose(state.vel, v["velocity"], atol=2e-3)  # differences read the filter
        errs.append(np.linalg.norm(obs["achieved_goal"] - v["true_position"]))
        if terminated or truncated:
            break
    # One at reset, then 60 a second, each delivered a frame late.
    assert abs(v["frames"] - 0.6 * len(errs)) <= 1.0
    assert v["lost"] == 0
    assert np.median(errs) < 1 * MM and max(errs) < 3 * MM
    env.close()


def test_a_camera_that_cannot_see_the_ball_is_refused_at_reset(strips):
    env = CameraObservation(gym.make("Labyrinth-v0", maze=strips),
                            camera={**TRACK_CAMERA, "exposure": 4.0})
    with pytest.raises(RuntimeError, match="does not see the ball"):
        env.reset(seed=0)
    env.close()


@pytest.mark.slow
def test_the_agent_plans_on_what_it_saw_and_steers_from_pixels(strips, frames):
    from controllers import PlanFollower, make_controller

    seen = map_from_image(frames["from -y"][0], strips.size_m)
    env = CameraObservation(gym.make("Labyrinth-v0", maze=strips, max_episode_steps=1500),
                            camera=TRACK_CAMERA)
    follower = PlanFollower(maze=seen, planner="convex", low=make_controller("mpc", env=env))
    obs, info = env.reset(seed=0, options={"start": (-0.12, -0.1), "goal": (-0.12, 0.02)})
    follower.reset(obs)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(follower.act(obs))
        done = terminated or truncated
    assert info["is_success"] and info["vision"]["lost"] == 0
    env.close()
