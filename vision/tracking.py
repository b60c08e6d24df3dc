"""The ball in camera frames: detection, a Kalman filter, and a tracker that reports lost frames.

Each frame, :class:`BallTracker` finds the board's markers near where they were (a window
around each; the whole image when one is missing) and fits the camera's projection of the board
(:func:`vision.reference.dlt`: the board's tilt is in it), finds the ball near where the
filter expects it (:func:`detect_ball`: a bright, grey, round blob of the size a ball of its
radius has there), maps its centroid onto the plane of the ball's centre, and updates a
constant-acceleration Kalman filter (:class:`KalmanFilter`) at the frame's exposure time. A frame
in which the board or the ball is not seen, or the blob is not ball-like (over-exposed, covered,
in a hole), is a lost frame: the filter only predicts.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import cv2
import numpy as np

from maze.camera import WALL_HEIGHT, fiducials
from maze.geometry import FRAME_THICKNESS, STEEL_BALL_RADIUS
from maze.kinematics import joints_of_tilt, rotation
from maze.numbers import plain
from vision.reference import (
    BoardNotFound,
    BoardView,
    _view,
    check_image,
    locate_board,
    refine_markers,
)

logger = logging.getLogger(__name__)

BALL_MAX_SATURATION = 70  # OpenCV units: the steel ball is grey (about 16), the board brown
BALL_MIN_VALUE = 70  # OpenCV units: darker pixels are holes and shaded wall sides
AREA_RANGE = (0.45, 1.6)  # accepted blob area, share of the ball's expected projected area
MAX_JUMP = 0.03  # m: a detection this far from the prediction is taken as a new track
# The filter's white-jerk spectral densities, (m/s^3)^2 s, and its measurement noise, m, chosen
# by measurement (python -m experiments.bench vision): with the known acceleration of the tilt as
# input the unknown part changes slowly; without it the whole acceleration must be followed.
JERK_WITH_INPUT = 3.0
JERK_ALONE = 30.0
MEASUREMENT_STD = 2.5e-4
GATE = 3.0  # standard deviations of innovation beyond which the filter's covariance is inflated


@dataclass(frozen=True)
class BallDetection:
    """The ball found in one frame.

    Attributes:
        position: ``(2,)`` board ``(x, y)`` of the ball's centre, metres.
        pixel: ``(2,)`` its centroid in the image, pixels.
        area: blob area, pixels.
        expected_area: the area a whole ball has there, pixels.
    """

    position: np.ndarray
    pixel: np.ndarray
    area: float
    expected_area: float


def _polygon_mask(shape: tuple[int, int], pts: np.ndarray, offset=(0, 0)) -> np.ndarray:
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(pts - offset).astype(np.int32), 1)
    return mask.astype(bool)


def detect_ball(image: np.ndarray, view: BoardView, radius: float = STEEL_BALL_RADIUS,
                size: tuple[float, float] | None = None, guess: np.ndarray | None = None,
                window: float | None = None, region: np.ndarray | None = None
                ) -> BallDetection | None:
    """The ball in one (undistorted) frame, or None.

    Args:
        image: ``(H, W, 3)`` uint8 RGB.
        view: where the board is in this frame.
        radius: the ball's radius, metres (its centre is at this height above the plate).
        size: playing area ``(width, height)``, metres: the search is kept inside it (or give
            ``region``).
        guess: ``(2,)`` pixel where the ball is expected; None to search the whole board.
        window: half side of the square searched around ``guess``, pixels.
        region: ``(H, W)`` bool, where the board is in the image (instead of ``size``).

    Returns:
        The detection, or None when no blob of a ball's colour, size and shape is there.
    """
    hgt, wid = image.shape[:2]
    if guess is not None and window is not None:
        x0, y0 = max(int(guess[0] - window), 0), max(int(guess[1] - window), 0)
        x1, y1 = min(int(guess[0] + window) + 2, wid), min(int(guess[1] + window) + 2, hgt)
    else:
        x0, y0, x1, y1 = 0, 0, wid, hgt
    if x1 - x0 < 3 or y1 - y0 < 3:
        return None
    crop = image[y0:y1, x0:x1]
    hsv = cv2.cvtColor(crop, cv2.COLOR_RGB2HSV)
    mask = (hsv[..., 1] <= BALL_MAX_SATURATION) & (hsv[..., 2] >= BALL_MIN_VALUE)
    if region is not None:
        mask &= region[y0:y1, x0:x1]
    elif size is not None:
        hw, hh = size[0] / 2, size[1] / 2
        area_px = view.project([[sx * hw, sy * hh, radius] for sx, sy in
                                ((1, 1), (-1, 1), (-1, -1), (1, -1))])
        mask &= _polygon_mask(mask.shape, area_px, (x0, y0))
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    if n < 2:
        return None
    centres = cents[1:] + (x0, y0)
    board = view.to_board(centres, radius)
    scale = view.scale(board, radius)
    expected = math.pi * (radius * scale) ** 2
    area = stats[1:, 4].astype(float)
    ok = (area >= AREA_RANGE[0] * expected) & (area <= AREA_RANGE[1] * expected)
    w, h = stats[1:, 2].astype(float), stats[1:, 3].astype(float)
    ok &= np.maximum(w, h) <= 2.6 * radius * scale  # round: no longer than a ball is wide
    if not ok.any():
        return None
    if guess is not None:
        score = np.hypot(*(centres - np.asarray(guess)).T)
    else:
        score = np.abs(area / expected - 1.0)
    i = int(np.flatnonzero(ok)[np.argmin(score[ok])])
    return BallDetection(board[i], centres[i], float(area[i]), float(expected[i]))


# ---------------------------------------------------------------------------- the filter
class KalmanFilter:
    """Kalman filter of a point in the plane at irregular times: constant acceleration, or
    known acceleration plus a slowly varying unknown part.

    Per axis the state is ``(p, v, b)``: position (m), velocity (m/s) and the acceleration not
    explained by the known input (m/s^2; without input, the whole acceleration), driven by
    white jerk of spectral density ``jerk`` (the discretised process noise of Bar-Shalom, Li and
    Kirubarajan, *Estimation with Applications to Tracking and Navigation*, section 6.2.3). The
    ball's acceleration is ``u + b`` for a known input ``u`` (piecewise constant over a
    prediction). A measurement is the position with standard deviation ``noise``. Both axes
    share the model and so one covariance.

    Args:
        jerk: white-jerk spectral density while a known input acts, (m/s^3)^2 s.
        jerk_alone: the same without a known input (the whole acceleration is unknown).
        noise: position measurement standard deviation, m.
    """

    def __init__(self, jerk: float = JERK_WITH_INPUT, noise: float = MEASUREMENT_STD,
                 jerk_alone: float = JERK_ALONE) -> None:
        for name, v in (("jerk", jerk), ("jerk_alone", jerk_alone), ("noise", noise)):
            if isinstance(v, bool) or not isinstance(v, int | float | np.number) or not (
                    math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {plain(v)}")
        self.jerk, self.jerk_alone, self.noise = float(jerk), float(jerk_alone), float(noise)
        self.gate = GATE
        self.x = np.zeros((3, 2))
        self.P = np.eye(3)
        self.t = 0.0

    def reset(self, position, t: float, velocity=(0.0, 0.0), vel_std: float = 0.05,
              acc_std: float = 1.0) -> None:
        """Start at ``position`` (m) at time ``t`` (s), with ``velocity`` (m/s)."""
        self.x = np.zeros((3, 2))
        self.x[0] = np.asarray(position, float)
        self.x[1] = np.asarray(velocity, float)
        self.P = np.diag([self.noise**2, vel_std**2, acc_std**2])
        self.t = float(t)

    def _transition(self, dt: float, jerk: float) -> tuple[np.ndarray, np.ndarray]:
        F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        Q = jerk * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6],
                                  [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                                  [dt**3 / 6, dt**2 / 2, dt]])
        return F, Q

    @staticmethod
    def _advance(x: np.ndarray, dt: float, u) -> np.ndarray:
        """The state ``(3, 2)`` after ``dt`` s of known input ``u`` (``(2,)`` m/s^2 or None)."""
        acc = x[2] if u is None else x[2] + u
        return np.stack([x[0] + x[1] * dt + acc * (dt * dt / 2), x[1] + acc * dt, x[2]])

    def predict(self, t: float, inputs=()) -> None:
        """Advance the state to time ``t`` (s; not before the current time).

        Args:
            t: s.
            inputs: the known acceleration as ``(start_time, (2,) m/s^2)`` pairs, sorted: each
                holds from its start until the next; before the first, none.
        """
        t = float(t)
        for t0, t1, u in _pieces(self.t, t, inputs):
            F, Q = self._transition(t1 - t0, self.jerk if u is not None else self.jerk_alone)
            self.x = self._advance(self.x, t1 - t0, u)
            self.P = F @ self.P @ F.T + Q
        self.t = max(self.t, t)

    def update(self, position) -> np.ndarray:
        """Correct with a measured position ``(2,)`` (m) at the current time; returns the
        innovation ``(2,)``, m.

        A measurement too far from the prediction for the filter's own covariance (more than
        :attr:`gate` standard deviations: a bounce off a wall, which no smooth model foresees)
        first inflates the covariance until it fits, so the filter follows the jump within a
        frame or two instead of lagging behind it.
        """
        z = np.asarray(position, float)
        innov = z - self.x[0]
        s = self.P[0, 0] + self.noise**2
        nis = float((innov**2).mean() / s)  # normalised innovation squared, per axis
        if nis > self.gate**2:
            self.P = self.P * (nis / self.gate**2)
            s = self.P[0, 0] + self.noise**2
        k = self.P[:, 0] / s
        self.x = self.x + np.outer(k, innov)
        self.P = self.P - np.outer(k, self.P[0])
        self.P = (self.P + self.P.T) / 2
        return innov

    def at(self, t: float, inputs=()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (known input included) ``(2,)`` each, predicted
        to time ``t`` (s) without changing the filter."""
        x = self.x
        u_last = None
        for t0, t1, u in _pieces(self.t, float(t), inputs):
            x = self._advance(x, t1 - t0, u)
            u_last = u
        if u_last is None:
            u_last = _input_at(float(t), inputs)
        acc = x[2] if u_last is None else x[2] + u_last
        return x[0].copy(), x[1].copy(), acc.copy()

    @property
    def position_std(self) -> float:
        """Standard deviation of the position estimate per axis, m."""
        return float(math.sqrt(max(self.P[0, 0], 0.0)))


def _input_at(t: float, inputs) -> np.ndarray | None:
    u = None
    for ts, val in inputs:
        if ts <= t + 1e-12:
            u = val
        else:
            break
    return None if u is None else np.asarray(u, float)


def _pieces(t_from: float, t_to: float, inputs):
    """``(t0, t1, u)`` pieces of ``[t_from, t_to]`` over which the input is constant."""
    if t_to <= t_from:
        return []
    cuts = [ts for ts, _ in inputs if t_from < ts < t_to]
    edges = [t_from, *cuts, t_to]
    return [(a, b, _input_at(a, inputs)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


# ---------------------------------------------------------------------------- the tracker
@dataclass(frozen=True)
class TrackState:
    """The tracker's estimate at one time.

    Attributes:
        position: ``(2,)`` m.
        velocity: ``(2,)`` m/s.
        acceleration: ``(2,)`` m/s^2.
        time: s.
        since_seen: seconds since the exposure of the last frame in which the ball was seen.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    time: float
    since_seen: float


def board_pose(tilt) -> np.ndarray:
    """``(4, 4)`` board-to-world transform of a board at ``tilt`` (rad; pivot at the origin)."""
    T = np.eye(4)
    T[:3, :3] = rotation(*joints_of_tilt(tilt))
    return T


class BallTracker:
    """Board and ball found in each frame, the ball's state filtered.

    Each frame the board's markers are found near where they were and the camera's projection
    of the board fitted to them. Given the board's tilt (its actuator's encoders), the camera is
    treated as fixed: each frame's projection, turned back by the tilt, refines a running mean
    of the camera's projection of the world, and the ball is measured through that mean turned
    by the frame's tilt, which is far less noisy than one frame's eight markers (and needs no
    markers in a frame once the camera is known). Without a tilt each frame stands alone.

    Frames arrive late (the camera's latency): :meth:`update` takes a frame's exposure time,
    and the known accelerations (:meth:`control`) between exposures are replayed, so the
    estimate at any later time (:meth:`estimate`) is predicted through the latency.

    Args:
        size: ``(width, height)`` of the playing area, metres.
        ball_radius: metres.
        wall_height: height of the board's frame (its markers), metres.
        calibration: ``(K, dist)`` of a camera with lens distortion, or None.
        jerk: the filter's white-jerk spectral density with a known input, (m/s^3)^2 s.
        jerk_alone: the same without one.
        noise: the filter's measurement standard deviation, m.
        camera_memory: frames over which the fixed camera's projection is averaged.
        marker_every: once the camera's projection has been averaged over ``camera_settle``
            frames, the markers are measured only in every ``marker_every``-th frame.
        camera_settle: frames of markers before the camera counts as known.

    Attributes:
        frames: frames processed since :meth:`reset`.
        lost: frames in which the board or the ball was not seen.
        view: the board's view in the last frame where it was found.
    """

    def __init__(self, size: tuple[float, float], ball_radius: float = STEEL_BALL_RADIUS,
                 wall_height: float = WALL_HEIGHT, calibration=None,
                 jerk: float = JERK_WITH_INPUT, noise: float = MEASUREMENT_STD,
                 jerk_alone: float = JERK_ALONE, camera_memory: int = 300,
                 marker_every: int = 10, camera_settle: int = 30) -> None:
        self.size = (float(size[0]), float(size[1]))
        self.radius = float(ball_radius)
        self.wall_height = float(wall_height)
        self.markers = fiducials(self.size, self.wall_height)
        self.calibration = None if calibration is None else tuple(
            np.asarray(c, float) for c in calibration)
        self.filter = KalmanFilter(jerk, noise, jerk_alone)
        self.camera_memory = int(camera_memory)
        self.marker_every, self.camera_settle = max(1, int(marker_every)), int(camera_settle)
        self.view: BoardView | None = None
        self._raw_markers: np.ndarray | None = None
        self._world = None  # running mean of the camera's (3, 4) projection of the world
        self._world_n = 0
        self._inputs: list[tuple[float, np.ndarray]] = []
        self.frames = self.lost = 0
        self._seen_at: float | None = None
        self.last: BallDetection | None = None

    # ------------------------------------------------------------------ episode
    def reset(self) -> None:
        """Forget the track and the counts (the camera's projection is kept: it has not
        moved)."""
        self.frames = self.lost = 0
        self._seen_at = None
        self.last = None
        self._inputs = []

    @property
    def started(self) -> bool:
        """Whether a track exists (a ball has been seen since :meth:`reset`)."""
        return self._seen_at is not None

    def control(self, t: float, acceleration) -> None:
        """The ball's known acceleration from time ``t`` (s) on, ``(2,)`` m/s^2 (for the ball
        on a tilted plate, ``g sin(tilt) / (1 + I / (m r^2))`` per axis)."""
        self._inputs.append((float(t), np.asarray(acceleration, float).copy()))

    # ------------------------------------------------------------------ per frame
    def _undistort(self, uv: np.ndarray) -> np.ndarray:
        if self.calibration is None:
            return uv
        K, dist = self.calibration
        ok = np.isfinite(uv[:, 0])
        out = uv.copy()
        if ok.any():
            out[ok] = cv2.undistortPoints(uv[ok].reshape(-1, 1, 2), K, dist, P=K).reshape(-1, 2)
        return out

    def _distort(self, uv: np.ndarray) -> np.ndarray:
        if self.calibration is None:
            return uv
        K, dist = self.calibration
        rays = cv2.undistortPoints(uv.reshape(-1, 1, 2), K, np.zeros(5))  # to normalised
        pts = np.column_stack([rays.reshape(-1, 2), np.ones(len(uv))])
        return cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, dist)[0].reshape(-1, 2)

    def _markers(self, image: np.ndarray) -> BoardView | None:
        """The board's view from this frame's markers alone, or None."""
        if self._raw_markers is not None and self.view is not None:
            win = 1.2 * self.markers.edges * self.view.scale(
                self.markers.points[:, :2], self.wall_height) + 4
            uv, _ = refine_markers(image, self._raw_markers, win)
            if not np.isnan(uv).any():
                view = _view(self.markers, self._undistort(uv), image.shape[:2])
                if view is not None and view.rms <= 1.0:
                    self._raw_markers = uv
                    return view
        try:
            source = image if self.calibration is None else cv2.undistort(image,
                                                                          *self.calibration)
            view = locate_board(source, self.size, self.wall_height, FRAME_THICKNESS)
        except BoardNotFound:
            return None
        self._raw_markers = self._distort(view.markers) if self.calibration else view.markers
        return view

    def locate(self, image: np.ndarray, tilt=None) -> BoardView | None:
        """The board's view in a frame: its markers, averaged through the fixed camera when
        the board's ``tilt`` ``(2,)`` (rad) is given (once the camera is known, its markers are
        measured again only every :attr:`marker_every` frames)."""
        if tilt is None:
            return self._markers(image)
        pose = board_pose(tilt)
        known = self._world is not None and self._world_n >= self.camera_settle
        view = None if known and self.frames % self.marker_every else self._markers(image)
        if view is not None and view.full:
            world = view.P @ np.linalg.inv(pose)
            world = world / np.linalg.norm(world[2, :3])
            self._world_n = min(self._world_n + 1, self.camera_memory)
            self._world = world if self._world is None else (
                self._world + (world - self._world) / self._world_n)
        if self._world is None:
            return view
        markers = view.markers if view is not None else np.full((8, 2), np.nan)
        return BoardView(self._world @ pose, markers, 0.0 if view is None else view.rms, True,
                         image.shape[:2])

    def update(self, image: np.ndarray, t: float, tilt=None) -> BallDetection | None:
        """Process one frame exposed at time ``t`` (s), the board at ``tilt`` (rad) if known:
        returns the detection, or None for a lost frame (counted in :attr:`lost`)."""
        image = check_image(image)
        self.frames += 1
        view = self.locate(image, tilt)
        det = None
        if view is not None:
            self.view = view
            guess = window = None
            if self.started:
                pos, vel, _ = self.filter.at(t, self._inputs)
                guess = view.project(np.append(pos, self.radius)[None])[0]
                ppm = float(view.scale(pos[None], self.radius)[0])
                lag = min(t - self._seen_at, 0.5)
                window = ppm * (3 * self.radius + 0.01 + 2.0 * lag + np.linalg.norm(vel) * 0.02)
                guess = self._distort(guess[None])[0]
            det = self._detect(image, view, guess, window)
            if det is None and guess is not None:
                det = self._detect(image, view, None, None)
        if det is None:
            self.lost += 1
            return None
        if not self.started or np.linalg.norm(
                det.position - self.filter.at(t, self._inputs)[0]) > MAX_JUMP:
            self.filter.reset(det.position, t)
        else:
            self.filter.predict(t, self._inputs)
            self.filter.update(det.position)
        current = _input_at(t, self._inputs)
        later = [(ts, u) for ts, u in self._inputs if ts > t]
        self._inputs = ([(float(t), current)] if current is not None else []) + later
        self._seen_at = float(t)
        self.last = det
        return det

    def _detect(self, image, view, guess, window) -> BallDetection | None:
        if self.calibration is not None:
            view = _DistortedView(view, self)  # search the distorted frame, measure undistorted
        return detect_ball(image, view, self.radius, self.size, guess, window)

    def estimate(self, t: float) -> TrackState:
        """The ball's state predicted to time ``t`` (s; at or after the last frame).

        Raises:
            RuntimeError: no ball seen yet.
        """
        if not self.started:
            raise RuntimeError("no ball seen yet: update the tracker with a frame first")
        p, v, a = self.filter.at(t, self._inputs)
        return TrackState(p, v, a, float(t), float(t) - self._seen_at)


class _DistortedView(BoardView):
    """A view whose pixels are those of the distorted frame (for searching in it)."""

    def __init__(self, view: BoardView, tracker: BallTracker) -> None:
        for name in ("P", "markers", "rms", "full", "shape"):
            object.__setattr__(self, name, getattr(view, name))
        object.__setattr__(self, "_tracker", tracker)

    def project(self, points) -> np.ndarray:
        return self._tracker._distort(BoardView.project(self, points))

    def to_board(self, uv, z: float) -> np.ndarray:
        return BoardView.to_board(self, self._tracker._undistort(
            np.asarray(uv, float).reshape(-1, 2)), z)
