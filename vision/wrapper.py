"""The ball as the camera sees it: a Gymnasium wrapper that replaces the true ball position.

:class:`CameraObservation` runs a :class:`~maze.camera.PerspectiveCamera` with the simulation
(a frame exposed at each tick of its clock, delivered after its latency) and a
:class:`~vision.tracking.BallTracker` on the delivered frames, and writes the tracked ball
into the observation in place of the true one. The layout of ``maze.env`` is kept: entries 0-7
are four ball positions, oldest first, one env step apart, 8-15 the board's tilts (the
actuator's encoders, unchanged), ``achieved_goal`` the ball's position.

Between frames the observation holds the filter's **prediction** to the step's time (through
the latency, with the known acceleration of the board's tilt as input), not the last frame's
estimate: a controller then acts on where the ball is now, not where it was a frame and a
latency ago. The four positions are the filter's present state written back one, two and three
steps (``p - k dt v + (k dt)^2 a / 2``), so a controller's finite differences read exactly the
filter's velocity and acceleration.

The env still judges the episode on the true state (success, falls, rewards); ``info`` gains
``"vision"``: frames, lost frames, seconds since the ball was last seen, and the true position
(for measuring, not for the agent).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from maze.camera import CameraConfig, PerspectiveCamera
from maze.observation import HISTORY
from vision.tracking import BallTracker


class CameraObservation(gym.Wrapper):
    """Observe the ball through a simulated camera instead of the simulator's state.

    Args:
        env: a ``Labyrinth-v0`` or ``LabyrinthLocal-v0`` env (wrappers around it are fine).
        camera: the camera (a :class:`~maze.camera.CameraConfig` or a dict of its fields);
            None for the board's own camera if it is a perspective one, else the default
            :class:`~maze.camera.CameraConfig`.
        tracker: tracker keyword arguments (``jerk``, ``noise``, ...); see
            :class:`~vision.tracking.BallTracker`.
        use_tilt: give the tracker the board's tilt (encoders): a fixed camera and the known
            acceleration of the tilt; False tracks from the frames alone.

    Raises:
        RuntimeError: at reset, when the camera does not see the ball (the message says so).
    """

    def __init__(self, env: gym.Env, camera: CameraConfig | dict | None = None,
                 tracker: dict | None = None, use_tilt: bool = True) -> None:
        super().__init__(env)
        board = env.unwrapped.board
        config = CameraConfig.of(camera)
        if config is None and isinstance(board.camera, PerspectiveCamera):
            self.camera = board.camera
        else:
            self.camera = PerspectiveCamera(board.geometry.size, config, board.wall_height)
        calibration = self.camera.calibration() if self.camera.config.distortion else None
        self.tracker = BallTracker(board.geometry.size, board.ball.radius, board.wall_height,
                                   calibration, **dict(tracker or {}))
        self.use_tilt = bool(use_tilt)
        self._gain = 9.81 / (1.0 + board.ball.inertia_factor)  # rolling ball on a slope
        self._dt = float(env.unwrapped.dt)
        self._t = 0.0
        self._tilts: dict[int, np.ndarray] = {}
        space = env.observation_space["observation"]
        self._low, self._high = space.low[: 2 * HISTORY], space.high[: 2 * HISTORY]

    # ------------------------------------------------------------------ gym API
    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        board = self.env.unwrapped.board
        self.tracker.reset()
        self._t = 0.0
        self._tilts = {}
        # The first frame is waited for: the ball is at rest, so waiting changes nothing.
        tilt = board.tilt()
        self._input(tilt)
        image = board.camera_image(camera=self.camera)
        self.camera.reset(self.camera.config.period)
        if self.tracker.update(image, 0.0, tilt if self.use_tilt else None) is None:
            raise RuntimeError("the camera does not see the ball at reset (over- or "
                               "under-exposed, covered, or the board out of view); check the "
                               "camera's config")
        return self._observe(obs, info), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        board = self.env.unwrapped.board
        self._t += self._dt
        tilt = board.tilt()
        self._input(tilt)
        key = self._key(self._t)
        self._tilts[key] = tilt
        for old in [k for k in self._tilts if k < key - 1_000_000]:  # keep a second
            del self._tilts[old]
        for frame in self.camera.step(self._t, board):
            seen_tilt = self._tilts.get(self._key(frame.exposure_time))
            self.tracker.update(frame.image, frame.exposure_time,
                                seen_tilt if self.use_tilt else None)
        return self._observe(obs, info), reward, terminated, truncated, info

    # ------------------------------------------------------------------ internals
    @staticmethod
    def _key(t: float) -> int:
        return int(round(t * 1e6))  # microseconds: exposure times are step times

    def _input(self, tilt: np.ndarray) -> None:
        if self.use_tilt:
            self.tracker.control(self._t, self._gain * np.sin(np.asarray(tilt, float)))

    def _observe(self, obs: dict, info: dict) -> dict:
        est = self.tracker.estimate(self._t)
        k = np.arange(HISTORY - 1, -1, -1, dtype=float)[:, None] * self._dt
        hist = est.position - k * est.velocity + 0.5 * k**2 * est.acceleration
        out = {key: np.array(v, copy=True) for key, v in obs.items()}
        vec = out["observation"]
        vec[: 2 * HISTORY] = np.clip(hist.reshape(-1), self._low, self._high)
        out["achieved_goal"] = vec[2 * HISTORY - 2 : 2 * HISTORY].copy()
        info["vision"] = {
            "frames": self.tracker.frames, "lost": self.tracker.lost,
            "since_seen": est.since_seen, "true_position": np.asarray(obs["achieved_goal"]),
            "velocity": est.velocity.astype(np.float32),
        }
        return out

    @property
    def lost_fraction(self) -> float:
        """Share of this episode's frames in which the ball was not seen."""
        return self.tracker.lost / self.tracker.frames if self.tracker.frames else math.nan
