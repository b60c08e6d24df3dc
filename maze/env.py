"""Gymnasium goal-conditioned environments on the simulated board.

``Labyrinth-v0`` is the whole task: roll the ball from the start to the goal of a layout.
``LabyrinthLocal-v0`` is the low-level skill: reach a nearby goal in straight line of sight of the
ball, the kind of hop a plan follower asks for between waypoints.

Observation (a float32 dict, HER-ready like panda-gym's goal envs):

``observation``, a vector in the order of the reference's section 4.2.4 (oldest first)::

    [0:8]    ball (x, y) at t-3, t-2, t-1, t       metres, board frame
    [8:16]   board tilt (tx, ty) at t-3 .. t        radians (tx > 0 rolls the ball to +x)
    [16:]    optional: the free-space map, flattened row-major, 1 free / 0 wall or hole
             (``include_map=True``; H * W entries)

``achieved_goal`` is the ball's (x, y) and ``desired_goal`` the goal's (x, y). The reference's
state also lists the goal; here it is ``desired_goal``, so a policy reads
``concat(observation, desired_goal)`` and hindsight relabelling stays consistent.

Reward is sparse: -1 per step until the ball is within ``goal_tolerance`` of the goal, 0 then,
minus ``collision_penalty`` for each wall contact that began in the step.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from maze.board import Board
from maze.layout import LayoutError, Maze, load_maze

logger = logging.getLogger(__name__)

HISTORY = 4  # positions and tilts kept in the observation (reference, section 4.2.4)


class LabyrinthEnv(gym.Env):
    """Start-to-goal ball rolling on a tilting board (``Labyrinth-v0``).

    Args:
        maze: a built-in name, a layout file path, or a :class:`~maze.layout.Maze`.
        ball: ball preset name (``steel``, ``glass``, ``wood``, ``balloon``).
        actuator: ``pid`` (the board's internal PID tracks the command) or ``direct``.
        max_tilt_deg: tilt commanded by a full-scale action, degrees (mechanical limit 10).
        max_steps: episode length limit (truncation), steps of 10 ms.
        goal_tolerance: success radius around the goal, metres.
        success_speed: if set, success also needs the ball slower than this, m/s.
        collision_penalty: reward subtracted per new wall contact.
        include_map: append the flattened free-space map to ``observation``.
        render_mode: ``rgb_array`` (overhead camera image) or ``human`` (PyBullet GUI).
        render_size: ``(width, height)`` of ``rgb_array`` frames, pixels.
        board_kwargs: extra arguments for :class:`~maze.board.Board` (PID gains, substeps...).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25}

    def __init__(
        self,
        maze: str | Maze = "classic",
        ball: str = "steel",
        actuator: str = "pid",
        max_tilt_deg: float = 5.0,
        max_steps: int = 500,
        goal_tolerance: float = 0.01,
        success_speed: float | None = None,
        collision_penalty: float = 0.0,
        include_map: bool = False,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (256, 256),
        board_kwargs: dict | None = None,
    ) -> None:
        super().__init__()
        self.maze = load_maze(maze)
        if not 0.0 < max_tilt_deg <= 10.0:
            raise ValueError(f"max_tilt_deg must be in (0, 10] degrees, got {max_tilt_deg}")
        if int(max_steps) != max_steps or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps}")
        if goal_tolerance <= 0:
            raise ValueError(f"goal_tolerance must be positive metres, got {goal_tolerance}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; use one of {self.metadata['render_modes']}"
            )
        self.max_tilt = float(np.deg2rad(max_tilt_deg))
        self.max_steps = int(max_steps)
        self.goal_tolerance = float(goal_tolerance)
        self.success_speed = success_speed
        self.collision_penalty = float(collision_penalty)
        self.include_map = bool(include_map)
        self.render_mode = render_mode
        self.render_size = tuple(int(v) for v in render_size)
        self.board = Board(
            self.maze, ball=ball, actuator=actuator, gui=render_mode == "human",
            **(board_kwargs or {}),
        )
        self.dt = self.board.dt

        half = np.array(self.maze.size_m, dtype=np.float32) / 2 + np.float32(0.05)
        lim_tilt = np.float32(np.deg2rad(10.0) * 1.05)
        low = np.concatenate([np.tile(-half, HISTORY), np.full(2 * HISTORY, -lim_tilt)])
        high = -low
        self._map = self.maze.free.astype(np.float32).ravel()
        if self.include_map:
            low = np.concatenate([low, np.zeros_like(self._map)])
            high = np.concatenate([high, np.ones_like(self._map)])
        self._obs_low, self._obs_high = low.astype(np.float32), high.astype(np.float32)
        self._obs_buf = np.zeros_like(self._obs_low)
        if self.include_map:
            self._obs_buf[4 * HISTORY :] = self._map
        goal_box = spaces.Box(-half, half, dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(self._obs_low, self._obs_high, dtype=np.float32),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

        self._pos_hist = np.zeros((HISTORY, 2), dtype=np.float32)
        self._tilt_hist = np.zeros((HISTORY, 2), dtype=np.float32)
        self.goal = np.zeros(2)
        self.start = np.zeros(2)
        self._steps = 0
        self._collisions = 0
        self._free_xy = self.maze.cell_to_world(self.maze.free_cells())

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"start", "goal"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: start, goal")
        start = options.get("start")
        goal = options.get("goal")
        start = self._checked_point(start, "start") if start is not None else self._draw_start()
        goal = self._checked_point(goal, "goal") if goal is not None else self._draw_goal(start)
        self.start, self.goal = start, goal
        self._goal32 = goal.astype(np.float32)
        self.board.reset(start, goal_xy=goal)
        self._steps = 0
        self._collisions = 0
        self._pos_hist[:] = self.board.ball_position()
        self._tilt_hist[:] = self.board.tilt()
        return self._obs(), self._info(None)

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ValueError(f"action must have 2 entries (ax, ay), got shape {np.shape(action)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action contains NaN or inf: {a.tolist()}")
        self.board.set_command(np.clip(a, -1.0, 1.0) * self.max_tilt)
        events = self.board.step()
        self._steps += 1
        self._collisions += events.new_contacts
        self._pos_hist[:-1] = self._pos_hist[1:]
        self._pos_hist[-1] = self.board.ball_position()
        self._tilt_hist[:-1] = self._tilt_hist[1:]
        self._tilt_hist[-1] = self.board.tilt()
        obs = self._obs()
        info = self._info(events)
        reward = -1.0 if info["distance"] > self.goal_tolerance else 0.0  # = compute_reward
        reward -= self.collision_penalty * events.new_contacts
        terminated = bool(info["is_success"] or events.fell or events.in_hole)
        truncated = self._steps >= self.max_steps and not terminated
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self.board.camera_image(*self.render_size)
        return None

    def close(self):
        if getattr(self, "board", None) is not None:
            self.board.close()
            self.board = None

    # ------------------------------------------------------------------ goals and rewards
    def goal_distance(self, achieved, desired) -> np.ndarray:
        """Euclidean distance over the last axis, metres."""
        diff = np.asarray(achieved, dtype=np.float64) - np.asarray(desired, dtype=np.float64)
        return np.linalg.norm(diff, axis=-1)

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """Sparse reward, vectorised over a leading axis.

        Args:
            achieved_goal: ``(2,)`` or ``(B, 2)`` ball positions, metres.
            desired_goal: same shape, goals.
            info: one info dict, an array/list of dicts (as HER libraries pass it), or None.
                Only used for the collision penalty (``collisions_step``).

        Returns:
            ``-1`` where the goal is farther than the tolerance, else ``0``; minus the collision
            penalty. A float for unbatched input, else a ``(B,)`` array.
        """
        d = self.goal_distance(achieved_goal, desired_goal)
        reward = -(d > self.goal_tolerance).astype(np.float64)
        if self.collision_penalty and info is not None:
            if isinstance(info, dict):
                hits = np.asarray(info.get("collisions_step", 0), dtype=np.float64)
            else:
                hits = np.array([i.get("collisions_step", 0) for i in np.ravel(info)], float)
                hits = hits.reshape(np.shape(d))
            reward = reward - self.collision_penalty * hits
        return float(reward) if np.ndim(reward) == 0 else reward

    # ------------------------------------------------------------------ internals
    def _obs(self) -> dict[str, np.ndarray]:
        vec = self._obs_buf
        vec[: 2 * HISTORY] = self._pos_hist.ravel()
        vec[2 * HISTORY : 4 * HISTORY] = self._tilt_hist.ravel()
        np.clip(vec, self._obs_low, self._obs_high, out=vec)
        return {
            "observation": vec.copy(),
            "achieved_goal": vec[2 * HISTORY - 2 : 2 * HISTORY].copy(),
            "desired_goal": self._goal32.copy(),
        }

    def _info(self, events) -> dict[str, Any]:
        vel = self.board.ball_velocity()
        speed = math.hypot(vel[0], vel[1])
        ball = self._pos_hist[-1]
        dist = math.hypot(float(ball[0]) - self.goal[0], float(ball[1]) - self.goal[1])
        success = dist <= self.goal_tolerance
        if success and self.success_speed is not None:
            success = speed <= self.success_speed
        fell = bool(events.fell) if events is not None else False
        hole = bool(events.in_hole) if events is not None else False
        return {
            "is_success": bool(success and not fell and not hole),
            "collisions": self._collisions,
            "collisions_step": events.new_contacts if events is not None else 0,
            "impulse": events.impulse if events is not None else 0.0,
            "fell": fell,
            "hole": hole,
            "ball_velocity": np.asarray(vel, dtype=np.float32),
            "speed": speed,
            "distance": dist,
            "steps": self._steps,
        }

    def _checked_point(self, xy, what: str) -> np.ndarray:
        p = np.asarray(xy, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{what} must be a finite (x, y) point in metres, got {xy!r}")
        if not self.maze.contains(p):
            w, h = self.maze.size_m
            raise LayoutError(
                f"{what} {tuple(p)} is outside the board (x in +-{w / 2:g}, y in +-{h / 2:g} m)"
            )
        r, c = self.maze.world_to_cell(p)
        if self.maze.walls[r, c]:
            raise LayoutError(f"{what} {tuple(p)} is on a wall (cell {(int(r), int(c))})")
        if self.maze.holes[r, c]:
            raise LayoutError(f"{what} {tuple(p)} is on a hole (cell {(int(r), int(c))})")
        return p

    def _random_free_point(self) -> np.ndarray:
        return self._free_xy[self.np_random.integers(len(self._free_xy))].copy()

    def _draw_start(self) -> np.ndarray:
        if self.maze.start is not None:
            return self.maze.cell_to_world(self.maze.start)
        return self._random_free_point()

    def _draw_goal(self, start: np.ndarray) -> np.ndarray:
        if self.maze.goal is not None:
            return self.maze.cell_to_world(self.maze.goal)
        for _ in range(100):
            goal = self._random_free_point()
            if np.linalg.norm(goal - start) > 2 * self.goal_tolerance:
                return goal
        return goal


class LabyrinthLocalEnv(LabyrinthEnv):
    """Short hops in line of sight (``LabyrinthLocal-v0``): the low-level skill.

    Each episode the ball starts at rest at a random free point and the goal is drawn within
    ``[min_goal_dist, max_goal_dist]`` metres of it, on a straight segment the ball can roll along
    without touching a wall (its clearance is the ball radius plus ``margin``). The layout's own
    start and goal are ignored unless given in ``reset(options=...)``.

    Args:
        maze: layout (default ``classic``: the corridors a plan follower meets).
        min_goal_dist: shortest hop, metres.
        max_goal_dist: longest hop, metres.
        margin: extra clearance of the hop beyond the ball radius, metres.
        max_steps: episode length limit (default 100 steps = 1 s).
        jitter: start points are cell centres moved by up to this share of a cell, where the
            clearance allows.
        **kwargs: as :class:`LabyrinthEnv`.
    """

    def __init__(
        self,
        maze: str | Maze = "classic",
        min_goal_dist: float = 0.02,
        max_goal_dist: float = 0.08,
        margin: float = 0.001,
        max_steps: int = 100,
        jitter: float = 0.25,
        **kwargs,
    ) -> None:
        if not 0 < min_goal_dist <= max_goal_dist:
            raise ValueError(
                f"need 0 < min_goal_dist <= max_goal_dist, got {min_goal_dist}, {max_goal_dist}"
            )
        super().__init__(maze=maze, max_steps=max_steps, **kwargs)
        self.min_goal_dist = float(min_goal_dist)
        self.max_goal_dist = float(max_goal_dist)
        self.clearance = self.board.ball.radius + float(margin)
        self.jitter = float(jitter)
        ok = self.maze.clearance_at(self._free_xy) >= self.clearance
        self._free_xy = self._free_xy[ok]
        if not len(self._free_xy):
            raise LayoutError(f"layout {self.maze.name!r} has no cell wide enough for the ball")

    def _draw_start(self) -> np.ndarray:
        base = self._random_free_point()
        shift = self.np_random.uniform(-1, 1, size=2) * self.jitter * self.maze.cell_size
        return base + shift if self.maze.clearance_at(base + shift) >= self.clearance else base

    def _draw_goal(self, start: np.ndarray) -> np.ndarray:
        goal = self._goal_in_sight(start)
        if goal is None:
            raise LayoutError(f"no goal in line of sight of {tuple(start)} on {self.maze.name!r}")
        return goal

    def _goal_in_sight(self, start: np.ndarray) -> np.ndarray | None:
        """A random point at a hop's distance in clear line of sight of ``start``, or None."""
        angles = self.np_random.uniform(0, 2 * np.pi, size=200)
        dists = self.np_random.uniform(self.min_goal_dist, self.max_goal_dist, size=200)
        for angle, dist in zip(angles, dists, strict=True):
            goal = start + dist * np.array([np.cos(angle), np.sin(angle)])
            if self.maze.segment_clear(start, goal, self.clearance):
                return goal
        return None

    def _draw_start_and_goal(self) -> tuple[np.ndarray, np.ndarray]:
        for _ in range(20):
            start = self._draw_start()
            goal = self._goal_in_sight(start)
            if goal is not None:
                return start, goal
        # Cramped layouts: hop between neighbouring cell centres, which always see each other.
        for _ in range(1000):
            start = self._random_free_point()
            d = np.linalg.norm(self._free_xy - start, axis=1)
            near = np.flatnonzero(np.isclose(d, self.maze.cell_size))
            if len(near):
                return start, self._free_xy[self.np_random.choice(near)].copy()
        raise LayoutError(f"layout {self.maze.name!r} has no two free cells side by side")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = dict(options or {})
        # The local task ignores the layout's own start and goal cells.
        if "start" not in options:
            super(LabyrinthEnv, self).reset(seed=seed)
            seed = None
            if "goal" in options:
                options["start"] = self._draw_start()
            else:
                options["start"], options["goal"] = self._draw_start_and_goal()
        return super().reset(seed=seed, options=options)
