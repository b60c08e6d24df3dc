"""Plan following: the high level's plan fed to a low-level controller, step by step.

The hierarchy of the reference (section 1.1): a plan is made at the start and remade only on
certain triggers, while the low-level controller acts every step. :class:`PlanFollower` holds the
plan and hands each of its jobs to a small part of its own:

- the plan itself comes from a waypoint graph (``planners.build``; built beforehand and passed in,
  or built here from a planner name), from the ball to the goal; with no planner the path is the
  straight line to the goal (the flat baseline, which the reference found fails on mazes);
- **reference tracking** (:class:`controllers.reference.PlanTracker`), for a low level whose
  ``act`` takes a ``reference`` (as ``cmpc`` does): the plan gets a speed profile
  (:func:`planners.speed_profile`: the ball's acceleration on the tilted board, the turn at each
  corner, rest at the goal, slowly through passages that leave less than ``narrow_room``), the
  ball is projected onto it every step and the low level is handed the next ``horizon`` steps of
  position and velocity along it: intermediate waypoints are passed at speed, the goal is
  reached slowly;
- **waypoint switching** (:class:`controllers.waypoints.WaypointSwitcher`), for the other low
  levels: they are handed the waypoints one by one (the next one when the current one is
  reached, or earlier when it is in sight and the ball is slow);
- **replanning** (:class:`controllers.replan.ReplanWatch`): from where the ball is, when it
  stops progressing, loses sight of its target, leaves the plan's corridor (tracking) or hits
  walls repeatedly (waypoints; a tracked ball in a passage barely wider than itself is guided by
  the walls).

The follower keeps the episode's plans, replan reasons and the ball's positions for the record.
"""

from __future__ import annotations

import inspect
import logging
import math

import numpy as np

from controllers.base import read_state
from controllers.replan import ReplanWatch
from controllers.waypoints import WaypointSwitcher
from maze.layout import Maze
from maze.numbers import plain

logger = logging.getLogger(__name__)


class PlanFollower:
    """Follow a plan from ``obs["achieved_goal"]`` to ``obs["desired_goal"]``.

    Args:
        maze: the layout.
        planner: a planner name (``planners.available()``), a ``planners.WaypointGraph``, or None
            for the flat baseline (straight at the goal).
        low: the low-level controller: any object with ``reset(obs)`` and
            ``act(obs, target_xy) -> action`` (one of :mod:`controllers`, or an external policy).
        ball_radius: the ball's radius, m; None reads it from ``low.physics`` (our
            controllers). An external policy without ``physics`` needs it given (or ``env``).
        dt: the env's control period, s (to estimate the ball's speed from the observation);
            None reads it from ``low.dt`` (our controllers), else from ``env``.
        env: the env the follower runs in; where ``ball_radius`` or ``dt`` is None and ``low``
            does not know it, it is read from the env's board.
        clearance: metres the planned path keeps from walls and the frame; None for the ball
            radius plus the layout's margin (:meth:`maze.Maze.clearances`).
        hole_clearance: metres the planned path keeps outside the holes' edges; None for
            the layout's hole margin (``maze.Maze.hole_margin``, 1 mm by default).
        planner_params: extra keyword arguments of ``planners.build``.
        seed: planner seed.
        shortcut: let the graph drop waypoints in line of sight of each other.
        radius: distance at which an intermediate waypoint counts as reached, m.
        goal_tolerance: distance at which the goal counts as reached, m (the env's tolerance).
        early_speed: switch to the next waypoint early when it is in sight and the ball is
            slower than this, m/s (0 disables early switching).
        sight_clearance: clearance of the sight line between ball and waypoint, m; None for half
            the ball radius.
        lost_steps: replan after the waypoint has been out of sight this many steps.
        stall_steps: replan after this many steps without ``progress`` towards the waypoint.
        progress: distance gain that counts as progress, m.
        max_hits: replan after this many new wall contacts within ``hit_window`` steps.
        hit_window: steps over which wall contacts are counted.
        max_replans: stop replanning after this many replans in an episode.
        speed_profile: follow the plan with a speed profile and a moving reference; None: when
            the low level's ``act`` takes a ``reference`` (it can track one).
        max_speed: the profile's top speed, m/s.
        max_accel: the profile's acceleration, m/s^2; None: ``accel_share`` of what the env's
            full-scale tilt gives a rolling ball (5/7 g sin(tilt)).
        accel_share: see ``max_accel``; the rest is the low level's margin to correct errors.
        horizon: reference steps handed to the low level; None: the low level's own ``h``
            (its prediction horizon) or 30.
        corridor: replan when the ball is farther than this from the plan for ``lost_steps``
            steps, m; None: 1.5 ball radii.
        lag: the low level's lag in turning the tilt, s, for the profile's corner speeds
            (:func:`planners.speed_profile`); None: the low level's own ``lag_at(points)`` (the
            tilt's swing time there) or 0.1 s.
        narrow_room: where the plan leaves the ball less than this much room (beyond its radius
            from walls, outside holes), the reference slows to ``narrow_speed``, m.
        narrow_speed: the speed through such passages, m/s (the walls guide a slow ball).
        use_corridor: hand the low level the plan's safe corridor with each reference
            (:mod:`planners.corridor`; a low level that can keeps every predicted position in
            it). Plans it cannot hold are counted in :attr:`corridor_failures`.
        racing_line: follow the minimum-time line through the corridor and its speeds
            (:mod:`planners.trajectory`) instead of the plan and its speed profile; lines that
            cannot be made are counted in :attr:`trajectory_failures` (the plan is followed).
        jerk_share: the share of the low level's fastest change of acceleration (its
            ``jerk_at``: the tilt-rate limit) the line's speeds plan with; the rest covers the
            actuator's settling, which that limit does not hold.
        line_accel_share: the share of the full tilt's acceleration, per axis, the racing
            line's speeds plan with (``accel_share`` stays the taut plan's profile's): the line
            keeps away from holes where it can and slows where it cannot, so it needs less
            margin for corrections.
        line_solver: ``"qp"`` (the racing line's QP and its speeds) or ``"nlp"`` (refined by
            the minimum-time NLP; needs CasADi).
    """

    def __init__(
        self,
        maze: Maze,
        planner=None,
        low=None,
        clearance: float | None = None,
        hole_clearance: float | None = None,
        planner_params: dict | None = None,
        seed: int = 0,
        shortcut: bool = False,
        radius: float = 0.008,
        goal_tolerance: float = 0.01,
        early_speed: float = 0.08,
        sight_clearance: float | None = None,
        lost_steps: int = 30,
        stall_steps: int = 200,
        progress: float = 0.003,
        max_hits: int = 3,
        hit_window: int = 100,
        max_replans: int = 30,
        ball_radius: float | None = None,
        dt: float | None = None,
        env=None,
        speed_profile: bool | None = None,
        max_speed: float = 0.5,
        max_accel: float | None = None,
        accel_share: float = 0.6,
        horizon: int | None = None,
        corridor: float | None = None,
        lag: float | None = None,
        narrow_room: float = 0.001,
        narrow_speed: float = 0.05,
        use_corridor: bool = True,
        racing_line: bool = True,
        jerk_share: float = 1.0,
        line_accel_share: float = 0.8,
        line_solver: str = "qp",
    ) -> None:
        if low is None:
            raise ValueError("PlanFollower needs a low-level controller (low=...)")
        for method in ("reset", "act"):
            if not callable(getattr(low, method, None)):
                raise TypeError(f"PlanFollower: low={type(low).__name__} has no {method}() "
                                f"method (a low level needs reset(obs) and act(obs, target_xy))")
        for key, v in (("radius", radius), ("goal_tolerance", goal_tolerance)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"PlanFollower: {key} must be a positive number of metres, "
                                 f"got {plain(v) if isinstance(v, int | float) else repr(v)}")
        _check_options(
            counts={"lost_steps": lost_steps, "stall_steps": stall_steps, "max_hits": max_hits,
                    "hit_window": hit_window, "max_replans": max_replans},
            amounts={"clearance": clearance, "hole_clearance": hole_clearance,
                     "early_speed": early_speed, "sight_clearance": sight_clearance,
                     "progress": progress, "corridor": corridor, "lag": lag,
                     "narrow_room": narrow_room, "narrow_speed": narrow_speed})
        self.maze, self.low = maze, low
        ball_r = _known("ball_radius", ball_radius, low, env)
        self.dt = _known("dt", dt, low, env)
        if hasattr(planner, "cspace") and clearance is None and hole_clearance is None:
            clearance, hole_clearance = planner.cspace.clearance, planner.cspace.hole_clearance
        wall, hole = maze.clearances(ball_r)
        self.clearance = wall if clearance is None else float(clearance)
        self.hole_clearance = hole if hole_clearance is None else float(hole_clearance)
        self.sight_clearance = 0.5 * ball_r if sight_clearance is None else float(sight_clearance)
        self.graph = self._graph(planner, planner_params or {}, seed)
        self.shortcut = bool(shortcut)
        self.radius, self.goal_tolerance = float(radius), float(goal_tolerance)
        self.early_speed = float(early_speed)
        self.lost_steps, self.stall_steps = int(lost_steps), int(stall_steps)
        self.progress = float(progress)
        self.max_hits, self.hit_window = int(max_hits), int(hit_window)
        self.max_replans = int(max_replans)
        self.tracking = (_takes_reference(low) if speed_profile is None
                         else bool(speed_profile))
        if self.tracking and not _takes_reference(low):
            raise ValueError(f"PlanFollower: speed_profile=True needs a low level whose act() "
                             f"takes a reference; {type(low).__name__}.act does not")
        for key, v in (("max_speed", max_speed), ("accel_share", accel_share)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"PlanFollower: {key} must be a positive number, got {plain(v)}")
        self.max_speed = float(max_speed)
        if max_accel is None:
            from planners.profile import max_accel_for_tilt

            tilt = getattr(low, "max_tilt", None)
            if tilt is None and env is not None:
                tilt = env.unwrapped.max_tilt
            max_accel = float(accel_share) * max_accel_for_tilt(
                float(tilt) if tilt is not None else math.radians(5.0))
        if not (math.isfinite(max_accel) and max_accel > 0):
            raise ValueError(f"PlanFollower: max_accel must be a positive number, got "
                             f"{plain(max_accel)}")
        self.max_accel = float(max_accel)
        if isinstance(horizon, bool) or (horizon is not None and (
                not isinstance(horizon, int | np.integer) or horizon < 1)):
            raise ValueError(f"PlanFollower: horizon must be an integer >= 1 (reference steps), "
                             f"got {plain(horizon)}")
        self.horizon = int(horizon if horizon is not None else getattr(low, "h", 30))
        self.corridor = 1.5 * ball_r if corridor is None else float(corridor)
        self.lag = None if lag is None else float(lag)
        self.ball_radius = ball_r
        self.narrow_room, self.narrow_speed = float(narrow_room), float(narrow_speed)
        self.use_corridor, self.racing_line = bool(use_corridor), bool(racing_line)
        if not (isinstance(jerk_share, int | float) and 0 < jerk_share <= 1):
            raise ValueError(f"PlanFollower: jerk_share must be in (0, 1], got {jerk_share!r}")
        self.jerk_share = float(jerk_share)
        if not (isinstance(line_accel_share, int | float) and 0 < line_accel_share <= 1):
            raise ValueError(f"PlanFollower: line_accel_share must be in (0, 1], got "
                             f"{line_accel_share!r}")
        tilt = getattr(low, "max_tilt", None)
        if tilt is None and env is not None:
            tilt = env.unwrapped.max_tilt
        from planners.profile import max_accel_for_tilt

        self.line_accel = float(line_accel_share) * max_accel_for_tilt(
            float(tilt) if tilt is not None else math.radians(5.0))
        if line_solver not in ("qp", "nlp"):
            raise ValueError(f"PlanFollower: line_solver must be 'qp' or 'nlp', got "
                             f"{line_solver!r}")
        self.line_solver = line_solver
        self.corridor_failures = self.trajectory_failures = 0
        self.trajectories: list = []
        self.path = np.zeros((0, 2))
        self.paths: list[np.ndarray] = []
        self.profiles: list = []
        self.replan_reasons: list[str] = []
        self._executed: list[np.ndarray] = []
        self._index = 0
        self._tracker = None
        self._switcher = None
        self._watch = ReplanWatch(maze, self.sight_clearance, self.hole_clearance,
                                  self.lost_steps, self.stall_steps, self.max_hits,
                                  self.hit_window)
        self.goal = np.zeros(2)

    def _graph(self, planner, params: dict, seed: int):
        if planner is None:
            return None
        import planners

        if isinstance(planner, str):
            known = planners.available()
            if planner not in known:
                raise ValueError(f"unknown planner {planner!r}; known: {', '.join(known)}")
            return planners.build(planner, self.maze, clearance=self.clearance,
                                  hole_clearance=self.hole_clearance, seed=seed,
                                  **params)
        if not hasattr(planner, "plan"):
            raise ValueError(f"planner must be a name, a WaypointGraph or None, got {planner!r}")
        if hasattr(planner, "check_maze"):
            planner.check_maze(self.maze)  # a graph of another maze plans through its walls
        return planner

    # ------------------------------------------------------------------ read-outs
    @property
    def waypoint(self) -> np.ndarray:
        """``(2,)`` the point the low-level controller heads for now, m."""
        return self.path[min(self._index, len(self.path) - 1)].copy()

    @property
    def waypoint_index(self) -> int:
        """Index of :attr:`waypoint` in :attr:`path`."""
        return self._index

    @property
    def replans(self) -> int:
        """Replans this episode (the first plan not counted)."""
        return max(len(self.paths) - 1, 0)

    @property
    def at_goal(self) -> bool:
        """Whether the last ball position seen is within ``goal_tolerance`` of the goal."""
        return bool(self._executed) and bool(
            np.linalg.norm(self._executed[-1] - self.goal) <= self.goal_tolerance)

    @property
    def executed(self) -> np.ndarray:
        """``(T, 2)`` ball positions seen by :meth:`act` this episode, m."""
        return np.asarray(self._executed).reshape(-1, 2)

    @property
    def reference_path(self):
        """The :class:`controllers.reference.PathReference` being followed, or None."""
        return self._tracker.ref if self._tracker is not None else None

    # ------------------------------------------------------------------ planning
    def reset(self, obs: dict) -> None:
        """Plan from the ball (``achieved_goal``) to ``desired_goal``.

        Raises:
            planners.NoPath: the planner cannot reach the goal.
        """
        self.goal = np.asarray(obs["desired_goal"], dtype=np.float64)[:2].copy()
        self.paths, self.profiles, self.replan_reasons, self._executed = [], [], [], []
        self.trajectories = []
        self.low.reset(obs)
        self._plan(np.asarray(obs["achieved_goal"], dtype=np.float64)[:2], self._speed(obs))

    def _speed(self, obs: dict) -> float:
        return float(np.linalg.norm(read_state(obs["observation"], self.dt).vel))

    def _plan(self, start: np.ndarray, speed: float = 0.0) -> None:
        if self.graph is None:
            path = np.stack([start, self.goal])
        else:
            path = np.asarray(self.graph.plan(start, self.goal, shortcut=self.shortcut), float)
        self.path = path
        self.paths.append(path)
        self._index = 1 if len(path) > 1 else 0
        self._watch.restart()
        if self.tracking:
            from controllers.reference import PlanTracker

            self._tracker = PlanTracker(
                path, self.maze, self.dt, self.max_accel, self.max_speed, speed,
                self.ball_radius, self.narrow_room, self.narrow_speed, self.progress,
                cspace=self.graph.cspace if self.graph is not None else None,
                lag=self._lag(path), graph=self.graph, use_corridor=self.use_corridor,
                racing_line=self.racing_line, jerk=self._jerk(), line_accel=self.line_accel,
                tracking_error=getattr(self.low, "tracking_error", None),
                line_solver=self.line_solver)
            self.profiles.append(self._tracker.profile)
            self.corridor_failures += self._tracker.corridor_error is not None
            self.trajectory_failures += self._tracker.trajectory_error is not None
            if self._tracker.trajectory is not None:
                self.trajectories.append(self._tracker.trajectory)
        else:
            self._switcher = WaypointSwitcher(path, self.maze, self.radius, self.early_speed,
                                              self.clearance, self.hole_clearance,
                                              self.progress)

    def _jerk(self):
        """The racing line's jerk limit: ``jerk_share`` of the low level's ``jerk_at``."""
        jerk_at = getattr(self.low, "jerk_at", None)
        if not callable(jerk_at):
            return math.inf
        share = self.jerk_share
        return lambda xy: share * np.asarray(jerk_at(xy), dtype=float)

    def _lag(self, path: np.ndarray):
        if self.lag is not None:
            return self.lag
        lag_at = getattr(self.low, "lag_at", None)
        return lag_at(path) if callable(lag_at) else 0.1

    def _replan(self, ball: np.ndarray, reason: str, speed: float = 0.0) -> None:
        if self.graph is None or self.replans >= self.max_replans:
            return
        import planners

        try:
            self._plan(ball, speed)
        except (planners.NoPath, ValueError) as exc:
            logger.warning("replan (%s) from %s failed: %s", reason, plain(ball), exc)
            self._watch.restart()
            return
        self.replan_reasons.append(reason)
        logger.debug("replanned (%s) from %s", reason, plain(ball))

    # ------------------------------------------------------------------ control
    def act(self, obs: dict, info: dict | None = None) -> np.ndarray:
        """The action for this step; ``info`` (the env's last step info) lets wall hits count."""
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)[:2]
        self._executed.append(ball.copy())
        self._watch.tick()
        if self.tracking:
            return self._act_tracking(obs, ball, info)
        self._advance(ball, obs)
        reason = self._trigger(ball, info)
        if reason is not None:
            self._replan(ball, reason)
            self._advance(ball, obs)
        return self.low.act(obs, self.waypoint)

    def _act_tracking(self, obs: dict, ball: np.ndarray, info: dict | None) -> np.ndarray:
        """Project the ball onto the plan, check the triggers, hand over the moving reference."""
        speed = self._speed(obs)
        self._project(ball, speed)
        watch, tracker = self._watch, self._tracker
        watch.on_plan(tracker.distance(ball) <= self.corridor)
        watch.watch(ball, tracker.nearest(), info)
        # Wall contacts alone do not replan a tracked plan: the ball is still on it, and in a
        # passage barely wider than the ball the walls guide it (they are counted all the same).
        reason = watch.reason_tracking(tracker.done)
        if reason is not None:
            self._replan(ball, reason, speed)
            self._project(ball, speed)
        # The reference starts from the ball's speed, plus the low level's reference_boost
        # (m/s; a tracking policy's, controllers.ddpg.ahead_goal: asked to go a little faster
        # than now, up to the profile, as in its training).
        ref = self._tracker.reference(
            self.horizon, speed_now=speed + float(getattr(self.low, "reference_boost", 0.0)))
        return self.low.act(obs, self.waypoint, reference=ref)

    def _project(self, ball: np.ndarray, speed: float) -> None:
        self._index, made = self._tracker.project(ball, speed)
        self._watch.progressed(made)

    def _advance(self, ball: np.ndarray, obs: dict) -> None:
        if self._switcher.advance(ball, lambda: self._speed(obs)):
            self._watch.since_progress, self._watch.unseen = 0, 0
        self._index = self._switcher.index

    def _trigger(self, ball: np.ndarray, info: dict | None) -> str | None:
        self._watch.progressed(self._switcher.closer(ball))
        self._watch.watch(ball, self.waypoint, info)
        return self._watch.reason_waypoints()


def _takes_reference(low) -> bool:
    """Whether ``low.act`` accepts a ``reference`` keyword (it tracks a moving reference)."""
    try:
        return "reference" in inspect.signature(low.act).parameters
    except (TypeError, ValueError):
        return False


def _known(key: str, value: float | None, low, env) -> float:
    """``value``, else what ``low`` (``physics.radius`` / ``dt``) or ``env`` knows of it.

    Raises:
        ValueError: nothing tells it, or it is not a positive number (naming ``key``).
    """
    if value is None:
        if key == "ball_radius":
            physics = getattr(low, "physics", None)
            value = getattr(physics, "radius", None)
            if value is None and env is not None:
                value = env.unwrapped.board.ball.radius
        else:
            value = getattr(low, "dt", None)
            if value is None and env is not None:
                value = env.unwrapped.dt
    if value is None:
        raise ValueError(f"PlanFollower: {key} is needed: the low level "
                         f"({type(low).__name__}) does not tell it; pass {key}=... or env=...")
    if isinstance(value, bool) or not isinstance(value, int | float | np.number) or \
            not np.isfinite(value) or value <= 0:
        raise ValueError(f"PlanFollower: {key} must be a positive number, got {plain(value)}")
    return float(value)


def _check_options(counts: dict, amounts: dict) -> None:
    """Refuses follower options of the wrong kind, naming the option: ``counts`` must be whole
    numbers (``max_replans`` >= 0, the others >= 1), ``amounts`` finite numbers >= 0 (or None
    where the follower has a default)."""
    for key, v in counts.items():
        low = 0 if key == "max_replans" else 1
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
            raise ValueError(f"PlanFollower: {key} must be an integer >= {low}, got {plain(v)}")
    for key, v in amounts.items():
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, int | float | np.number) \
                or not math.isfinite(v) or v < 0:
            raise ValueError(f"PlanFollower: {key} must be a finite number >= 0, got {plain(v)}")
