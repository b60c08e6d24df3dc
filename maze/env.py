"""Gymnasium goal-conditioned environments on the simulated board.

``Labyrinth-v0`` is the whole task: roll the ball from the start to the goal of a layout.
``LabyrinthLocal-v0`` is the low-level skill: reach a nearby goal in straight line of sight of the
ball, the kind of hop a plan follower asks for between waypoints.

Observation (a float32 dict, HER-ready like panda-gym's goal envs):

``observation``, a vector in the order of the reference's section 4.2.4 (oldest first; the
env's :class:`maze.observation.ObsLayout`, ``env.unwrapped.obs_layout``, owns the slices)::

    [0:8]    ball (x, y) at t-3, t-2, t-1, t       metres, board frame
    [8:16]   board tilt (tx, ty) at t-3 .. t        radians (tx > 0 rolls the ball to +x)
    [16:]    optional: the free-space map, flattened row-major, 1 free / 0 wall or hole
             (``include_map=True``; H * W entries)

``achieved_goal`` is the ball's (x, y) and ``desired_goal`` the goal's (x, y). The reference's
state also lists the goal; here it is ``desired_goal``, so a policy reads
``concat(observation, desired_goal)`` and hindsight relabelling stays consistent.

Velocity goals (``goal_velocity=True``): a goal is a position *and* the velocity the ball should
have there, ``(x, y, vx, vy)`` in metres and m/s (zero at the end of a plan, the speed profile's
value at an intermediate waypoint); ``achieved_goal`` is the ball's ``(x, y, vx, vy)`` (its velocity
relative to the board). Success needs both: the position within ``goal_tolerance`` and the
velocity error ``|v - v_goal|`` within ``velocity_tolerance + velocity_rel_tolerance * |v_goal|``
(2.5 cm/s at a stop, plus a quarter of the speed when the goal is passed at speed). The default
stays the position-only goal of the reference. With ``arrival_ends=True`` an episode ends when the
ball first comes within ``goal_tolerance`` of the goal: a success if its velocity is right then,
a failure if not (a plan follower's env ends at that moment too, so a policy trained so arrives
slowly instead of braking inside the tolerance disc).

Reward is sparse by default: -1 per step until the ball is within ``goal_tolerance`` of the goal,
0 then, minus ``collision_penalty`` for each wall contact that began in the step. With
``reward_type="dense"`` (``LabyrinthDense-v0``) it is minus the geodesic distance from the ball
to the goal in metres: the shortest way of the ball centre around walls and holes
(:mod:`maze.geodesic`), not the straight line; ``compute_reward`` gives the same, vectorised.

Any board works, grid or metric, at any resolution: starts and goals are drawn over the places
where the ball fits (exact geometry, not cell centres), goals in the start's connected region,
and the default episode limit grows with the layout (:func:`default_max_steps`). Truncation
follows Gymnasium's conventions: with ``gym.make(..., max_episode_steps=N)`` the TimeLimit
wrapper alone decides; otherwise the env truncates at its own ``max_steps``.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from maze.board import Board
from maze.geometry import DEFAULT_HOLE_CLEARANCE, DEFAULT_MARGIN, Raster
from maze.layout import LayoutError, Maze, load_maze
from maze.numbers import plain
from maze.observation import HISTORY, ObsLayout, Sensing
from maze.path_hops import PathHops
from maze.perturb import ObservationChannel, Perturbation, PerturbValues, episode_rng

logger = logging.getLogger(__name__)

PLACE_MARGIN = 2e-4  # m beyond the ball's radius from walls where a ball is put down
BASE_TIME = 10.0  # s: default episode limit = BASE_TIME + PACE * longest route
# s per metre of the longest route: 0.1 m/s on average, the pace of a ball that slows for every
# turn of a 2 cm corridor at 5 degrees of tilt (the board needs ~0.1-0.3 s to swing its tilt).
PACE = 10.0
VELOCITY_TOLERANCE = 0.025  # m/s: velocity-goal success at a stop
VELOCITY_REL_TOLERANCE = 0.25  # share of the goal's speed added to the tolerance at speed
GOAL_SPEED_BOUND = 2.0  # m/s: bound of the velocity entries of goal spaces
REWARD_TYPES = ("sparse", "dense")
# m: the dense reward's C-space grows walls by the ball's radius less this (a ball resting on a
# wall sinks into it by about 0.01 mm, PHYSICS.md; it must still count as free)
CONTACT_SLACK = 1e-4


class DeferToTimeLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Hands truncation to Gymnasium's ``TimeLimit`` when ``gym.make`` applied one.

    ``gym.make(id, max_episode_steps=N)`` wraps the env in a ``TimeLimit`` of ``N`` steps, but
    the env cannot see it; the registered ids add this wrapper after it (an ``EnvSpec``
    additional wrapper), and it switches the env's own limit off when a ``TimeLimit`` sits
    below it. It changes nothing else.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        inner = env
        while isinstance(inner, gym.Wrapper):
            if isinstance(inner, gym.wrappers.TimeLimit):
                env.unwrapped.defer_time_limit = True
                break
            inner = inner.env


def default_max_steps(maze: Maze, ball_radius: float, dt: float) -> int:
    """An episode limit that fits the layout: ``10 s + 10 s/m`` times the longest route a ball
    centre may need (:meth:`maze.geometry.Geometry.route_length_bound`), in steps of ``dt``."""
    length = maze.geometry.route_length_bound(ball_radius)
    return int(math.ceil((BASE_TIME + PACE * length) / dt))


def _positive(name: str, value, allow_zero: bool = False) -> float:
    """A finite positive (or non-negative) number, or a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ValueError(f"{name} must be a number, got {plain(value)}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise ValueError(f"{name} must be {need}, got {plain(value)}")
    return v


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
        goal_velocity: goals are ``(x, y, vx, vy)`` (position and velocity) instead of
            ``(x, y)``; see the module docstring.
        velocity_tolerance: velocity-goal success: the velocity error allowed at a stop, m/s.
        velocity_rel_tolerance: velocity-goal success: the share of the goal's speed added to
            ``velocity_tolerance`` (a relative tolerance at speed).
        arrival_ends: velocity goals: the episode ends (terminated) when the ball first comes
            within ``goal_tolerance`` of the goal, whatever its velocity (success only with the
            velocity within tolerance).
        include_map: append the flattened free-space map to ``observation``.
        sensing: the local geometry around the ball appended to ``observation`` (after any
            map): a dict of :class:`maze.observation.Sensing` (``rays``, ``ray_range``,
            ``patch``, ``patch_cell``), or None for none.
        render_mode: ``rgb_array`` (overhead camera image) or ``human`` (PyBullet GUI).
        render_size: ``(width, height)`` of ``rgb_array`` frames, pixels.
        board_kwargs: extra arguments for :class:`~maze.board.Board` (PID gains, substeps...).
        perturb: physics that is not the nominal one (:mod:`maze.perturb`): a dict of named
            perturbations, each a value or a ``(low, high)`` range drawn per episode; None: the
            nominal physics, bitwise as without the argument. This episode's values are
            :attr:`perturbation`.
        reward_type: ``"sparse"`` (-1 until the goal is reached, then 0) or ``"dense"`` (minus
            the geodesic distance to the goal, metres; position goals only).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25}

    def __init__(
        self,
        maze: str | Maze = "classic",
        ball: str = "steel",
        actuator: str = "pid",
        max_tilt_deg: float = 5.0,
        max_steps: int | None = None,
        goal_tolerance: float = 0.01,
        success_speed: float | None = None,
        collision_penalty: float = 0.0,
        include_map: bool = False,
        map_cell: float | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (256, 256),
        board_kwargs: dict | None = None,
        goal_velocity: bool = False,
        velocity_tolerance: float = VELOCITY_TOLERANCE,
        velocity_rel_tolerance: float = VELOCITY_REL_TOLERANCE,
        arrival_ends: bool = False,
        perturb: dict | None = None,
        reward_type: str = "sparse",
        sensing: dict | None = None,
    ) -> None:
        super().__init__()
        self.board = None
        self.perturb = Perturbation.of(perturb)
        self.perturbation: PerturbValues | None = None  # this episode's (None: nominal)
        self._channel: ObservationChannel | None = None
        self._perturb_rng: np.random.Generator | None = None
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {', '.join(REWARD_TYPES)}, got "
                             f"{reward_type!r}")
        if reward_type == "dense" and goal_velocity:
            raise ValueError("reward_type='dense' needs position goals (goal_velocity=False): "
                             "the geodesic distance has no velocity part")
        self.reward_type = reward_type
        self._geodesic = self._goal_field = None
        if not isinstance(goal_velocity, bool | np.bool_):
            raise ValueError(f"goal_velocity must be True or False, got {goal_velocity!r}")
        self.goal_velocity = bool(goal_velocity)
        if not isinstance(arrival_ends, bool | np.bool_):
            raise ValueError(f"arrival_ends must be True or False, got {arrival_ends!r}")
        self.arrival_ends = bool(arrival_ends)
        self.velocity_tolerance = _positive("velocity_tolerance", velocity_tolerance)
        self.velocity_rel_tolerance = _positive("velocity_rel_tolerance", velocity_rel_tolerance,
                                                allow_zero=True)
        self.maze = load_maze(maze)
        max_tilt_deg = _positive("max_tilt_deg", max_tilt_deg)
        if max_tilt_deg > 10.0:
            raise ValueError(f"max_tilt_deg must be in (0, 10] degrees, got {max_tilt_deg}")
        if max_steps is not None and (isinstance(max_steps, bool) or not isinstance(
                max_steps, int | np.integer | float) or not float(max_steps).is_integer()
                or max_steps < 1):
            raise ValueError(f"max_steps must be a positive integer or None, got "
                             f"{plain(max_steps)}")
        self.goal_tolerance = _positive("goal_tolerance", goal_tolerance)
        self.success_speed = (None if success_speed is None
                              else _positive("success_speed", success_speed))
        self.collision_penalty = _positive("collision_penalty", collision_penalty, allow_zero=True)
        if not isinstance(include_map, bool | np.bool_):
            raise ValueError(f"include_map must be True or False, got {include_map!r}")
        if map_cell is not None:
            map_cell = _positive("map_cell", map_cell)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; use one of {self.metadata['render_modes']}"
            )
        from maze.camera import check_image_size

        self.render_size = check_image_size("render_size", render_size)
        if board_kwargs is not None and not isinstance(board_kwargs, dict):
            raise ValueError(f"board_kwargs must be a dict, got {board_kwargs!r}")
        self.max_tilt = float(np.deg2rad(max_tilt_deg))
        self.include_map = bool(include_map)
        self.render_mode = render_mode
        self.board = Board(
            self.maze, ball=ball, actuator=actuator, gui=render_mode == "human",
            goal_radius=self.goal_tolerance, **(board_kwargs or {}),
        )
        self.dt = self.board.dt
        radius = self.board.ball.radius
        self.max_steps = (default_max_steps(self.maze, radius, self.dt) if max_steps is None
                          else int(max_steps))
        # Where a ball is put down: its radius plus a hair from walls, 1 mm outside holes.
        self.place_clearance = radius + PLACE_MARGIN
        self.place_hole_clearance = DEFAULT_HOLE_CLEARANCE

        half = np.array(self.maze.size_m, dtype=np.float32) / 2 + np.float32(0.05)
        lim_tilt = np.float32(self.board.max_angle * 1.05)
        low = np.concatenate([np.tile(-half, HISTORY), np.full(2 * HISTORY, -lim_tilt)])
        high = -low
        self.map_cell = map_cell if map_cell is not None else default_map_cell(self.maze, radius)
        self._map = free_map(self.maze, self.map_cell).ravel() if self.include_map else None
        if self.include_map:
            low = np.concatenate([low, np.zeros_like(self._map)])
            high = np.concatenate([high, np.ones_like(self._map)])
        self._obs_low, self._obs_high = low.astype(np.float32), high.astype(np.float32)
        self._obs_buf = np.zeros_like(self._obs_low)
        if self.include_map:
            self._obs_buf[4 * HISTORY :] = self._map
        extras = (("map", len(self._map)),) if self.include_map else ()
        self.sensing = Sensing.from_config(sensing, radius)
        if self.sensing is not None:  # the local geometry: distances (m) and 0/1 cells
            top = np.concatenate([np.full(2 * self.sensing.rays, self.sensing.ray_range),
                                  np.ones(2 * self.sensing.patch ** 2)]).astype(np.float32)
            self._obs_low = np.concatenate([self._obs_low, np.zeros_like(top)])
            self._obs_high = np.concatenate([self._obs_high, top])
            self._obs_buf = np.concatenate([self._obs_buf, np.zeros_like(top)])
            extras = extras + self.sensing.extras()
        self.obs_layout = ObsLayout(HISTORY, self.dt, extras)
        if self.goal_velocity:
            vmax = np.full(2, GOAL_SPEED_BOUND, dtype=np.float32)
            goal_box = spaces.Box(np.concatenate([-half, -vmax]), np.concatenate([half, vmax]),
                                  dtype=np.float32)
        else:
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
        self._outlier = HISTORY  # steps the observation is still clipped to its bounds
        self._tilt_hist = np.zeros((HISTORY, 2), dtype=np.float32)
        self.goal = np.zeros(2)
        self.goal_vel = np.zeros(2)  # m/s: the velocity part of a velocity goal
        self.start = np.zeros(2)
        self._goal32 = self.goal.astype(np.float32)
        self._vel = np.zeros(2)
        self._steps = 0
        self._collisions = 0
        self._limit = self.max_steps
        self.defer_time_limit = False  # set by DeferToTimeLimit under gym.make's TimeLimit
        self._regions = None

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._check_open()
        super().reset(seed=seed)
        # Gymnasium's convention: a TimeLimit of gym.make(max_episode_steps=...) decides alone.
        self._limit = None if self.defer_time_limit else self.max_steps
        options = dict(options or {})
        unknown = set(options) - {"start", "goal", "goal_velocity"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: start, goal, "
                             f"goal_velocity")
        start = options.get("start")
        goal = options.get("goal")
        goal_vel = options.get("goal_velocity")
        if goal_vel is not None and not self.goal_velocity:
            raise ValueError("reset option goal_velocity needs an env made with "
                             "goal_velocity=True")
        if goal is not None and self.goal_velocity and np.size(goal) == 4:
            if goal_vel is None:  # a whole (x, y, vx, vy) goal
                goal_vel = np.asarray(goal, dtype=float).reshape(-1)[2:]
            goal = np.asarray(goal, dtype=float).reshape(-1)[:2]
        start = self._checked_point(start, "start") if start is not None else self._draw_start()
        drawn = goal is None
        goal = self._checked_point(goal, "goal") if goal is not None else self._draw_goal(start)
        self.start, self.goal = start, goal
        if goal_vel is not None:
            self.goal_vel = self._checked_velocity(goal_vel)
        elif self.goal_velocity and drawn:
            self.goal_vel = self.draw_goal_velocity(start, goal)
        else:
            self.goal_vel = np.zeros(2)
        self._goal32 = self._goal_vector()
        if self.perturb is not None:
            self._perturb_rng = episode_rng(seed, self.np_random)
            self.perturbation = self.perturb.sample(self._perturb_rng)
            self.board.set_perturbation(self.perturbation)
        elif self.perturbation is not None:  # a change made by perturb_now ends with its episode
            self.board.set_perturbation(None)
            self.perturbation = None
        if self.reward_type == "dense":
            self._goal_field = self.geodesic.to_goal(goal)
        self.board.reset(start, goal_xy=goal)
        self._steps = 0
        self._collisions = 0
        self._pos_hist[:] = self.board.ball_position()
        self._tilt_hist[:] = self.board.tilt()
        self._outlier = HISTORY
        self._vel = np.asarray(self.board.ball_velocity(), dtype=np.float64)
        self._channel = None
        if self.perturbation is not None and self.perturbation.observation:
            v = self.perturbation
            self._channel = ObservationChannel(HISTORY, v.obs_delay_steps, v.obs_noise,
                                               self._perturb_rng)
            self._channel.reset(self._pos_hist[-1], self._tilt_hist[-1], self._vel)
        return self._obs(), self._info(None)

    def step(self, action):
        self._check_open()
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"action must be 2 numbers (ax, ay), got {action!r}") from None
        if a.shape != (2,):
            raise ValueError(f"action must have 2 entries (ax, ay), got shape {np.shape(action)}")
        # Two Python floats from here on: numpy's calls on a (2,) array cost more than the math.
        ax, ay = a.tolist()
        if not (math.isfinite(ax) and math.isfinite(ay)):
            raise ValueError(f"action contains NaN or inf: {a.tolist()}")
        mt = self.max_tilt
        self.board.set_command((min(max(ax, -1.0), 1.0) * mt, min(max(ay, -1.0), 1.0) * mt))
        events = self.board.step()
        self._steps += 1
        self._collisions += events.new_contacts
        self._pos_hist[:-1] = self._pos_hist[1:]
        self._pos_hist[-1] = self.board.ball_position()
        self._tilt_hist[:-1] = self._tilt_hist[1:]
        self._tilt_hist[-1] = self.board.tilt()
        self._vel = np.asarray(self.board.ball_velocity(), dtype=np.float64)
        if self._channel is not None:
            self._channel.record(self._pos_hist[-1], self._tilt_hist[-1], self._vel)
        obs = self._obs()
        info = self._info(events)
        if self._goal_field is not None:  # dense: = compute_reward, one point at a time
            reward = -self._goal_field(self._pos_hist[-1])
        else:
            reward = 0.0 if self._goal_reached(info["distance"]) else -1.0  # = compute_reward
        reward -= self.collision_penalty * events.new_contacts
        terminated = bool(info["is_success"] or events.fell or events.in_hole)
        if self.arrival_ends and info["distance"] <= self.goal_tolerance:
            terminated = True
        truncated = self._limit is not None and self._steps >= self._limit and not terminated
        return obs, reward, terminated, truncated, info

    def perturb_now(self, perturb: dict | Perturbation | None) -> PerturbValues | None:
        """Change the physics in the middle of an episode (a step change of a parameter), from
        the next step on; ranges are drawn from this episode's perturbation generator.

        The keys of what the controller sees (``obs_delay_steps``, ``obs_noise_m``) change only
        at a reset.

        Returns:
            The values now in force (None: nominal).

        Raises:
            ValueError: a bad perturbation (named by its key), or a change of the observation.
        """
        self._check_open()
        spec = Perturbation.of(perturb)
        rng = self._perturb_rng if self._perturb_rng is not None else episode_rng(
            None, self.np_random)
        values = None if spec is None else spec.sample(rng)
        seen = (0, 0.0) if values is None else (values.obs_delay_steps, values.obs_noise)
        now = ((0, 0.0) if self.perturbation is None else
               (self.perturbation.obs_delay_steps, self.perturbation.obs_noise))
        if seen != now:
            raise ValueError("obs_delay_steps and obs_noise_m change only at a reset "
                             f"(now {now}, asked {seen})")
        self.board.set_perturbation(values)
        self.perturbation = values
        return values

    def render(self):
        self._check_open()
        if self.render_mode == "rgb_array":
            return self.board.camera_image(*self.render_size)
        return None

    def close(self):
        if getattr(self, "board", None) is not None:
            self.board.close()
            self.board = None
        self._closed = True

    def _check_open(self) -> None:
        if getattr(self, "_closed", False) or self.board is None:
            raise RuntimeError("this env is closed; make a new one (gym.make) to go on")

    # ------------------------------------------------------------------ goals and rewards
    def goal_distance(self, achieved, desired) -> np.ndarray:
        """Euclidean distance over the last axis, metres."""
        diff = np.asarray(achieved, dtype=np.float64) - np.asarray(desired, dtype=np.float64)
        return np.linalg.norm(diff, axis=-1)

    @property
    def geodesic(self):
        """The shortest ways of the ball centre on this board (:class:`maze.geodesic.Geodesic`:
        walls grown by the ball's radius less :data:`CONTACT_SLACK`, holes as they are),
        built on first use."""
        if self._geodesic is None:
            from maze.geodesic import Geodesic

            self._geodesic = Geodesic(self.maze.geometry,
                                      self.board.ball.radius - CONTACT_SLACK, 0.0)
        return self._geodesic

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """The reward, vectorised over a leading axis (sparse or dense, as the env's).

        Args:
            achieved_goal: ``(2,)`` or ``(B, 2)`` ball positions, metres.
            desired_goal: same shape, goals.
            info: one info dict, an array/list of dicts (as HER libraries pass it), or None.
                Only used for the collision penalty (``collisions_step``).

        Returns:
            Sparse: ``-1`` where the goal is farther than the tolerance, else ``0``. Dense:
            minus the geodesic distance, metres. Minus the collision penalty. A float for
            unbatched input, else a ``(B,)`` array.
        """
        if self.reward_type == "dense":
            a = np.asarray(achieved_goal, dtype=np.float64)
            reward = -np.asarray(self.geodesic.distance(a[..., :2], np.asarray(
                desired_goal, dtype=np.float64)[..., :2]), dtype=np.float64)
            d = reward
        elif self.goal_velocity:
            reward = self.goal_success(achieved_goal, desired_goal).astype(np.float64) - 1.0
            d = reward
        else:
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

    def goal_success(self, achieved_goal, desired_goal) -> np.ndarray:
        """Whether achieved goals meet desired ones, vectorised over leading axes.

        Args:
            achieved_goal: ``(..., 2)`` positions, or ``(..., 4)`` positions and velocities
                (metres, m/s) of a velocity-goal env.
            desired_goal: the same shape.

        Returns:
            ``(...)`` bool: the position within ``goal_tolerance`` and, for velocity goals, the
            velocity error within ``velocity_tolerance + velocity_rel_tolerance * |v_goal|``.
        """
        a = np.asarray(achieved_goal, dtype=np.float64)
        g = np.asarray(desired_goal, dtype=np.float64)
        ok = np.linalg.norm(a[..., :2] - g[..., :2], axis=-1) <= self.goal_tolerance
        if a.shape[-1] == 4 and g.shape[-1] == 4:
            err = np.linalg.norm(a[..., 2:] - g[..., 2:], axis=-1)
            tol = self.velocity_tolerance + self.velocity_rel_tolerance * np.linalg.norm(
                g[..., 2:], axis=-1)
            ok = ok & (err <= tol)
        return ok

    def goal_arrived(self, achieved_goal, desired_goal) -> np.ndarray:
        """Whether the ball is within ``goal_tolerance`` of the goal's position, vectorised:
        ``(...)`` bool for ``(..., 2)`` or ``(..., 4)`` goals. With ``arrival_ends`` this ends
        an episode (and a relabelled transition, in hindsight replay); else never."""
        a = np.asarray(achieved_goal, dtype=np.float64)
        g = np.asarray(desired_goal, dtype=np.float64)
        near = np.linalg.norm(a[..., :2] - g[..., :2], axis=-1) <= self.goal_tolerance
        return near & self.arrival_ends

    def draw_goal_velocity(self, start, goal, rng: np.random.Generator | None = None
                           ) -> np.ndarray:
        """The velocity of a drawn goal, m/s: at rest here (a plan ends at rest); the local env
        passes some goals at speed (:meth:`LabyrinthLocalEnv.draw_goal_velocity`)."""
        del start, goal, rng
        return np.zeros(2)

    def _goal_vector(self) -> np.ndarray:
        if self.goal_velocity:
            return np.concatenate([self.goal, self.goal_vel]).astype(np.float32)
        return self.goal.astype(np.float32)

    def _goal_reached(self, distance: float) -> bool:
        """Success of the current goal from the position error ``distance`` and the ball's
        velocity (velocity goals)."""
        if distance > self.goal_tolerance:
            return False
        if not self.goal_velocity:
            return True
        err = math.hypot(self._vel[0] - self.goal_vel[0], self._vel[1] - self.goal_vel[1])
        tol = self.velocity_tolerance + self.velocity_rel_tolerance * math.hypot(*self.goal_vel)
        return err <= tol

    def _checked_velocity(self, v) -> np.ndarray:
        try:
            out = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"goal_velocity must be a finite (vx, vy) in m/s, got {v!r}"
                             ) from None
        if out.shape != (2,) or not np.all(np.isfinite(out)) or \
                np.any(np.abs(out) > GOAL_SPEED_BOUND):
            raise ValueError(f"goal_velocity must be a finite (vx, vy) within "
                             f"+-{GOAL_SPEED_BOUND:g} m/s, got {v!r}")
        return out

    # ------------------------------------------------------------------ internals
    def _obs(self) -> dict[str, np.ndarray]:
        vec = self._obs_buf
        vel = self._vel
        if self._channel is None:
            vec[: 2 * HISTORY] = self._pos_hist.ravel()
            vec[2 * HISTORY : 4 * HISTORY] = self._tilt_hist.ravel()
        else:  # what the camera and the encoders show: late, noisy (maze.perturb)
            pos, tilt, vel = self._channel.seen()
            vec[: 2 * HISTORY] = pos.ravel()
            vec[2 * HISTORY : 4 * HISTORY] = tilt.ravel()
            self._outlier = HISTORY  # a seen position may lie anywhere: always clipped
        if self.sensing is not None:  # the board's geometry round the position the agent sees
            seen = self._pos_hist[-1] if self._channel is None else pos[-1]
            vec[len(vec) - self.sensing.size:] = self.sensing.features(self.maze.geometry, seen)
            self._outlier = max(self._outlier, 1)
        # Clip only while an entry may lie outside the bounds (a ball off the board): the
        # newest position and tilt are checked here, and an outlier stays HISTORY steps.
        px, py = vec[2 * HISTORY - 2 : 2 * HISTORY].tolist()
        tx, ty = vec[4 * HISTORY - 2 : 4 * HISTORY].tolist()
        hx, hy, lim = self._obs_high[0], self._obs_high[1], self._obs_high[2 * HISTORY]
        if abs(px) > hx or abs(py) > hy or abs(tx) > lim or abs(ty) > lim or px != px:
            self._outlier = HISTORY
        if self._outlier:
            np.clip(vec, self._obs_low, self._obs_high, out=vec)
            self._outlier -= 1
        achieved = vec[2 * HISTORY - 2 : 2 * HISTORY].copy()
        if self.goal_velocity:
            vel = np.clip(vel, -GOAL_SPEED_BOUND, GOAL_SPEED_BOUND).astype(np.float32)
            achieved = np.concatenate([achieved, vel])
        return {
            "observation": vec.copy(),
            "achieved_goal": achieved,
            "desired_goal": self._goal32.copy(),
        }

    def _info(self, events) -> dict[str, Any]:
        vel = self._vel
        speed = math.hypot(vel[0], vel[1])
        ball = self._pos_hist[-1]
        dist = math.hypot(float(ball[0]) - self.goal[0], float(ball[1]) - self.goal[1])
        success = self._goal_reached(dist)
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
            "velocity_error": math.hypot(vel[0] - self.goal_vel[0], vel[1] - self.goal_vel[1]),
        }

    def _checked_point(self, xy, what: str) -> np.ndarray:
        try:
            p = np.asarray(xy, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{what} must be a finite (x, y) point in metres, got {xy!r}"
                             ) from None
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{what} must be a finite (x, y) point in metres, got {xy!r}")
        g = self.maze.geometry
        where = f"{what} ({p[0]:.4f}, {p[1]:.4f}) m"
        if not bool(g.contains(p)):
            w, h = self.maze.size_m
            raise LayoutError(f"{where} is outside the board (x in +-{w / 2:g}, y in "
                              f"+-{h / 2:g} m)")
        if int(g.hole_at(p)) >= 0:
            raise LayoutError(f"{where} is over a hole")
        d = float(g.wall_distance(p))
        if d <= 0:
            raise LayoutError(f"{where} is on a wall")
        r = self.board.ball.radius
        if what == "start" and d < r - 1e-9:
            raise LayoutError(f"{where} leaves the ball no room: {d * 1000:.2f} mm from a wall, "
                              f"the ball's radius is {r * 1000:.2f} mm")
        return p

    def _region_parts(self) -> list:
        """The connected free regions where a ball can be put down, largest first."""
        if self._regions is None:
            self._regions = self.maze.geometry.regions(self.place_clearance,
                                                       self.place_hole_clearance)
            if not self._regions:
                raise LayoutError(
                    f"layout {self.maze.name!r} has no place for a ball of radius "
                    f"{self.board.ball.radius * 1000:.2f} mm")
            self._region_weights = np.array([r.area for r in self._regions])
            self._region_weights /= self._region_weights.sum()
        return self._regions

    def _region_of(self, xy) -> int | None:
        """Index of the free region holding ``xy`` (the nearest one within 1 mm), or None."""
        import shapely

        pt = shapely.Point(float(xy[0]), float(xy[1]))
        d = [r.distance(pt) for r in self._region_parts()]
        i = int(np.argmin(d))
        return i if d[i] <= 1e-3 else None

    def fit_point(self, xy) -> np.ndarray:
        """The nearest point to ``xy`` (world metres) where the ball can be put down: ``xy``
        itself where it fits (a grid cell's centre may lie closer to a wall than the ball's
        radius on a fine grid).

        Raises:
            LayoutError: no such point on the board.
        """
        p = self.maze.geometry.nearest_fit(xy, self.place_clearance, self.place_hole_clearance)
        if p is None:
            raise LayoutError(f"no place for the ball near {tuple(np.round(xy, 4))} on "
                              f"{self.maze.name!r}")
        return p

    def free_point(self, rng: np.random.Generator | None = None, near=None) -> np.ndarray:
        """A point where the ball fits, uniform over the free area, drawn with ``rng`` (default
        the env's own generator); with ``near``, in the same connected region as that point."""
        region = None if near is None else self._region_of(near)
        parts = self._region_parts()
        gen = self.np_random if rng is None else rng
        if region is None:
            region = int(gen.choice(len(parts), p=self._region_weights))
        return self.maze.geometry.sample_in(gen, parts[region], self.place_clearance,
                                            self.place_hole_clearance)[0]

    def _draw_start(self) -> np.ndarray:
        if self.maze.start_xy is not None:
            return self.fit_point(self.maze.start_xy)
        return self.free_point()

    def _draw_goal(self, start: np.ndarray) -> np.ndarray:
        if self.maze.goal_xy is not None:
            return self.fit_point(self.maze.goal_xy)
        goal = start
        for _ in range(100):
            goal = self.free_point(near=start)
            if np.linalg.norm(goal - start) > 2 * self.goal_tolerance:
                return goal
        return goal


def default_map_cell(maze: Maze, ball_radius: float) -> float:
    """The map's cell for ``include_map``: a grid's own cell, but never finer than the ball's
    radius (a metric board's map uses the ball's radius)."""
    if maze.is_board:
        return float(ball_radius)
    return max(float(maze.cell_size), float(ball_radius))


def free_map(maze: Maze, cell: float) -> np.ndarray:
    """``(rows, cols)`` float32 share of each map cell's floor that is free (not wall, not hole).

    Each map cell is judged at 4 x 4 points (exact geometry); a grid layout at its own cell size
    gives exactly its free cells (1 free, 0 wall or hole).
    """
    g = maze.geometry
    coarse = Raster.over(g.size, cell)
    fine = Raster(cell / 4.0, (coarse.shape[0] * 4, coarse.shape[1] * 4), coarse.x0, coarse.y0)
    pts = fine.centres()
    free = (g.contains(pts) & (g.wall_distance(pts, edge=False) > 0) & (g.hole_at(pts) < 0))
    rows, cols = coarse.shape
    return free.reshape(rows, 4, cols, 4).mean(axis=(1, 3)).astype(np.float32)


HOP_KEYS = ("min_goal_dist", "max_goal_dist", "goal_speed", "moving_goal_share")


def hop_ranges(min_goal_dist, max_goal_dist, goal_speed, moving_goal_share
               ) -> tuple[float, float, tuple[float, float], float]:
    """The hop settings of :class:`LabyrinthLocalEnv` (the names of ``HOP_KEYS``) checked:
    ``(min_goal_dist, max_goal_dist, (speed_low, speed_high), moving_goal_share)`` in metres,
    m/s and a share in ``[0, 1]``, or a ValueError naming the setting."""
    share = _positive("moving_goal_share", moving_goal_share, allow_zero=True)
    if share > 1.0:
        raise ValueError(f"moving_goal_share must lie in [0, 1], got {moving_goal_share!r}")
    try:
        v_lo, v_hi = (float(v) for v in goal_speed)
    except (TypeError, ValueError):
        raise ValueError(f"goal_speed must be (low, high) in m/s, got {goal_speed!r}") from None
    if not (math.isfinite(v_lo) and math.isfinite(v_hi) and 0 <= v_lo <= v_hi):
        raise ValueError(f"goal_speed must be (low, high) with 0 <= low <= high, got "
                         f"{goal_speed!r}")
    lo = _positive("min_goal_dist", min_goal_dist)
    hi = _positive("max_goal_dist", max_goal_dist)
    if lo > hi:
        raise ValueError(
            f"need min_goal_dist <= max_goal_dist, got {min_goal_dist}, {max_goal_dist}")
    return lo, hi, (v_lo, v_hi), share


class LabyrinthLocalEnv(LabyrinthEnv):
    """Short hops in line of sight (``LabyrinthLocal-v0``): the low-level skill.

    Each episode the ball starts at rest at a random point where it fits and the goal is drawn
    within ``[min_goal_dist, max_goal_dist]`` metres of it, on a straight segment the ball can
    roll along without touching a wall (its centre keeps the ball radius plus ``margin`` from
    walls and ``margin`` outside holes). On a layout too cramped for the shortest hop the goal
    is the farthest point in clear sight among the tries. The layout's own start and goal are
    ignored unless given in ``reset(options=...)``.

    Args:
        maze: layout (default ``classic``: the corridors a plan follower meets).
        min_goal_dist: shortest hop, metres.
        max_goal_dist: longest hop, metres.
        margin: extra clearance of the hop beyond the ball radius, metres.
        max_steps: episode length limit (default 100 steps = 1 s, a hop's time, whatever the
            layout's size).
        jitter: accepted for older configs and ignored (starts are drawn over the free area).
        moving_goal_share: velocity goals (``goal_velocity=True``) only: the share of drawn
            goals that are passed at speed, like a plan follower's intermediate waypoints
            (the others are at rest, like the end of a plan).
        goal_speed: ``(low, high)`` speed of a goal passed at speed, m/s; a hop of ``d``
            metres gets at most ``sqrt(2 * goal_accel * d)`` (what the ball can gain on it).
        goal_accel: acceleration behind that cap, m/s^2 (half of what a 5 degree tilt gives).
        goal_turn_deg: a moving goal's velocity points along the hop turned by up to this many
            degrees either way (the turn of a path at a waypoint).
        axis_share: the share of hop directions drawn along the board's axes instead of at
            any angle, so that hops are found along corridors barely wider than the ball
            (where a hop at a random angle is almost never clear).
        hop_path: ``(K, 2)`` a plan on this board, metres: hops are then drawn along it
            (:class:`maze.path_hops.PathHops`): the ball starts at rest at a point of the plan,
            each goal is the farthest point up to a hop's distance ahead along the plan in clear
            sight of the ball (its centre keeps the ball radius from walls and half the layout's
            hole margin outside holes), passed in the plan's direction; ``goal_turn_deg`` and
            ``axis_share`` are not used.
        hop_path_speed: ``(K,)`` the plan's speed profile, m/s: a goal passed at speed is no
            faster than the profile there (None: the ``goal_speed`` and ``goal_accel`` caps
            only).
        **kwargs: as :class:`LabyrinthEnv`.
    """

    def __init__(
        self,
        maze: str | Maze = "classic",
        min_goal_dist: float = 0.02,
        max_goal_dist: float = 0.08,
        margin: float = DEFAULT_MARGIN,
        max_steps: int | None = 100,
        jitter: float | None = None,
        moving_goal_share: float = 0.5,
        goal_speed: tuple[float, float] = (0.03, 0.2),
        goal_accel: float = 0.3,
        goal_turn_deg: float = 45.0,
        axis_share: float = 0.0,
        hop_path=None,
        hop_path_speed=None,
        **kwargs,
    ) -> None:
        del jitter
        axis_share = _positive("axis_share", axis_share, allow_zero=True)
        if axis_share > 1.0:
            raise ValueError(f"axis_share must lie in [0, 1], got {axis_share!r}")
        self.axis_share = axis_share
        lo, hi, (v_lo, v_hi), share = hop_ranges(min_goal_dist, max_goal_dist, goal_speed,
                                                 moving_goal_share)
        self.moving_goal_share = share
        self.goal_speed = (v_lo, v_hi)
        self.goal_accel = _positive("goal_accel", goal_accel)
        self.goal_turn = math.radians(_positive("goal_turn_deg", goal_turn_deg, allow_zero=True))
        margin = _positive("margin", margin, allow_zero=True)
        super().__init__(maze=maze, max_steps=max_steps, **kwargs)
        self.min_goal_dist, self.max_goal_dist = lo, hi
        self.margin = margin
        self.clearance = self.board.ball.radius + margin
        self.hole_clearance = margin
        self.place_clearance = max(self.place_clearance, self.clearance)
        self.place_hole_clearance = max(self.place_hole_clearance, self.hole_clearance)
        self._region_parts()  # fail now, not at the first reset, on a board with no room
        self._check_reach(lo)
        self.hop_path = None
        if hop_path is not None:
            self.hop_path = PathHops(hop_path, hop_path_speed, self.maze.geometry,
                                     self.board.ball.radius,
                                     0.5 * self.maze.clearances(self.board.ball.radius)[1],
                                     min_hop=max(2 * self.goal_tolerance, lo))
            outside = np.flatnonzero(~np.asarray(self.maze.geometry.contains(
                self.hop_path.path), dtype=bool))
            if len(outside):
                q = self.hop_path.path[outside[0]]
                raise LayoutError(f"hop_path point {int(outside[0])} ({q[0]:.4f}, {q[1]:.4f}) m "
                                  f"is outside the board {self.maze.name!r}")
        elif hop_path_speed is not None:
            raise ValueError("hop_path_speed needs hop_path (the plan it is the profile of)")

    def _check_reach(self, min_goal_dist: float) -> None:
        w, h = self.maze.size_m
        reach = math.hypot(max(w - 2 * self.clearance, 0.0), max(h - 2 * self.clearance, 0.0))
        if min_goal_dist > reach:
            raise ValueError(
                f"min_goal_dist={min_goal_dist:.4g} m is longer than any hop on "
                f"{self.maze.name!r} ({w:.4g} x {h:.4g} m: two points where the ball fits are at "
                f"most {reach:.4g} m apart)")

    def set_hops(self, min_goal_dist: float | None = None, max_goal_dist: float | None = None,
                 goal_speed: tuple[float, float] | None = None,
                 moving_goal_share: float | None = None) -> None:
        """Changes how the next hops are drawn (a training curriculum's stages); None keeps a
        setting. Checked as in the constructor, all together before any is changed.

        Args:
            min_goal_dist: shortest hop, metres.
            max_goal_dist: longest hop, metres.
            goal_speed: ``(low, high)`` speed of a goal passed at speed, m/s.
            moving_goal_share: share of goals passed at speed, in ``[0, 1]``.

        Raises:
            ValueError: naming the setting (or a shortest hop longer than the layout allows).
        """
        lo, hi, speed, share = hop_ranges(
            self.min_goal_dist if min_goal_dist is None else min_goal_dist,
            self.max_goal_dist if max_goal_dist is None else max_goal_dist,
            self.goal_speed if goal_speed is None else goal_speed,
            self.moving_goal_share if moving_goal_share is None else moving_goal_share)
        self._check_reach(lo)
        self.min_goal_dist, self.max_goal_dist = lo, hi
        self.goal_speed, self.moving_goal_share = speed, share

    def _draw_start(self) -> np.ndarray:
        return self.free_point()

    def draw_goal_velocity(self, start, goal, rng: np.random.Generator | None = None,
                           moving: bool | None = None) -> np.ndarray:
        """The velocity of a drawn hop goal, m/s (zero unless ``goal_velocity``).

        With probability ``moving_goal_share`` (or when ``moving`` is True) the goal is passed at
        a speed drawn from ``goal_speed``, capped at ``sqrt(2 goal_accel |goal - start|)``, in
        the hop's direction turned by up to ``goal_turn_deg``; otherwise it is at rest.

        Args:
            start: ``(2,)`` where the hop starts, m.
            goal: ``(2,)`` the hop's goal, m.
            rng: the generator (default the env's own).
            moving: force a moving (True) or resting (False) goal; None draws it.
        """
        gen = self.np_random if rng is None else rng
        if not self.goal_velocity:
            return np.zeros(2)
        u = gen.random(3)  # always three draws: the stream does not depend on the outcome
        if moving is None:
            moving = bool(u[0] < self.moving_goal_share)
        d = np.asarray(goal, dtype=float) - np.asarray(start, dtype=float)
        length = float(np.hypot(*d))
        if not moving or length <= 0:
            return np.zeros(2)
        lo, hi = self.goal_speed
        hi = min(hi, math.sqrt(2.0 * self.goal_accel * length))
        speed = lo + u[1] * max(hi - lo, 0.0) if hi > lo else hi
        angle = math.atan2(d[1], d[0]) + (2.0 * u[2] - 1.0) * self.goal_turn
        return speed * np.array([math.cos(angle), math.sin(angle)])

    def draw_hop(self, start, rng: np.random.Generator | None = None,
                 moving: bool | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """A hop from ``start``: a goal at a hop's distance in clear line of sight (walls and
        holes kept at the env's clearances) and its velocity (:meth:`draw_goal_velocity`).

        Returns:
            ``(goal (2,), velocity (2,))`` in metres and m/s, or None when no hop is clear.
        """
        gen = self.np_random if rng is None else rng
        if self.hop_path is not None:
            hop = self.hop_path.goal(start, gen.uniform(self.min_goal_dist, self.max_goal_dist))
            if hop is None:
                return None
            return hop[0], self._path_velocity(start, hop, gen, moving)
        goal = self._goal_in_sight(np.asarray(start, dtype=float), rng=gen)
        if goal is None:
            return None
        return goal, self.draw_goal_velocity(start, goal, rng=gen, moving=moving)

    def _path_velocity(self, start, hop, rng: np.random.Generator, moving: bool | None
                       ) -> np.ndarray:
        """The velocity of a goal drawn along :attr:`hop_path`: as :meth:`draw_goal_velocity`,
        in the plan's direction there, no faster than its profile; at rest at the plan's end."""
        goal, direction, s = hop
        if not self.goal_velocity:
            return np.zeros(2)
        u = rng.random(3)
        if moving is None:
            moving = bool(u[0] < self.moving_goal_share)
        length = float(np.hypot(*(np.asarray(goal) - np.asarray(start, dtype=float)[:2])))
        if not moving or length <= 0 or s >= self.hop_path.length - 1e-6:
            return np.zeros(2)
        lo, hi = self.goal_speed
        hi = min(hi, math.sqrt(2.0 * self.goal_accel * length), self.hop_path.speed_at(s))
        speed = lo + u[1] * max(hi - lo, 0.0) if hi > lo else hi
        return speed * np.asarray(direction, dtype=float)

    def _draw_goal(self, start: np.ndarray) -> np.ndarray:
        goal = self._goal_in_sight(start)
        if goal is None:
            raise LayoutError(f"no goal in line of sight of {tuple(np.round(start, 4))} on "
                              f"{self.maze.name!r}")
        return goal

    def _goal_in_sight(self, start: np.ndarray, tries: int = 64,
                       allow_short: bool = False, rng: np.random.Generator | None = None
                       ) -> np.ndarray | None:
        """A random point at a hop's distance in clear line of sight of ``start``, or None.

        With ``allow_short``, when no hop of at least ``min_goal_dist`` is clear the longest
        clear one among the tries (at least twice the goal tolerance) is returned instead.
        """
        gen = self.np_random if rng is None else rng
        angles = gen.uniform(0, 2 * np.pi, size=tries)
        dists = gen.uniform(self.min_goal_dist, self.max_goal_dist, size=tries)
        if self.axis_share > 0:  # (no extra draws when 0: the position task's stream is kept)
            axis = gen.random(tries) < self.axis_share
            angles[axis] = np.round(angles[axis] / (np.pi / 2)) * (np.pi / 2)
        dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        goals = start + dists[:, None] * dirs
        g = self.maze.geometry
        ok = g.segment_clear(np.broadcast_to(start, goals.shape), goals, self.clearance,
                             self.hole_clearance)
        if ok.any():
            return goals[int(np.argmax(ok))].copy()
        if not allow_short:
            return None
        # Cramped: shrink each try to the part in clear sight (bisection), keep the longest.
        lo, hi = np.zeros(tries), dists.copy()
        for _ in range(12):
            mid = (lo + hi) / 2
            clear = g.segment_clear(np.broadcast_to(start, goals.shape),
                                    start + mid[:, None] * dirs, self.clearance,
                                    self.hole_clearance)
            lo, hi = np.where(clear, mid, lo), np.where(clear, hi, mid)
        best = int(np.argmax(lo))
        if lo[best] < 2 * self.goal_tolerance:
            return None
        if lo[best] < self.min_goal_dist and not self.__dict__.get("_said_short"):
            self._said_short = True  # once per env: the hops drawn here are shorter than asked
            logger.warning("%s: no hop of min_goal_dist=%.4g m in clear sight of some starts; "
                           "drawing shorter hops there (down to %.4g m)", self.maze.name,
                           self.min_goal_dist, 2 * self.goal_tolerance)
        return start + lo[best] * dirs[best]

    def _draw_start_and_goal(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """A start and a goal in clear sight of it, with the goal's velocity when it is drawn
        with them (along :attr:`hop_path`), else None."""
        if self.hop_path is not None:
            for _ in range(40):
                start = self.hop_path.start(self.np_random)
                hop = self.draw_hop(start)
                if hop is not None:
                    return start, hop[0], hop[1]
            raise LayoutError(f"hop_path on {self.maze.name!r}: no goal in clear sight ahead of "
                              f"40 points drawn along it")
        for attempt in range(40):
            start = self._draw_start()
            goal = self._goal_in_sight(start, allow_short=attempt >= 20)
            if goal is not None:
                return start, goal, None
        raise LayoutError(f"layout {self.maze.name!r} has no free straight stretch of "
                          f"{2 * self.goal_tolerance * 100:g} cm for a hop")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = dict(options or {})
        # The local task ignores the layout's own start and goal.
        if "start" not in options:
            self._check_open()
            super(LabyrinthEnv, self).reset(seed=seed)
            seed = None
            if "goal" in options:
                options["start"] = self._draw_start()
            else:
                start, goal, vel = self._draw_start_and_goal()
                options["start"], options["goal"] = start, goal
                if self.goal_velocity and "goal_velocity" not in options:
                    options["goal_velocity"] = (vel if vel is not None else
                                                self.draw_goal_velocity(start, goal))
        return super().reset(seed=seed, options=options)
