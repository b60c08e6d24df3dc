"""Plan following: the high level's waypoints fed one by one to a low-level controller.

The hierarchy of the reference (section 1.1): a plan is made at the start and remade only on
certain triggers, while the low-level controller acts every step. Here the triggers are: no
progress towards the current waypoint for a while, the waypoint out of sight for a while, or
repeated wall hits. A replan starts from where the ball is. The waypoint advances when the ball is
within ``radius`` of it, or earlier when the next one is already in line of sight and the ball is
slow (the reference's "changing the waypoint prematurely", section 4.2.1). The last waypoint is the
goal, reached within ``goal_tolerance``. With no planner the path is the straight line to the goal
(the flat baseline, which the reference found fails on whole mazes).
"""

from __future__ import annotations

import logging

import numpy as np

from controllers.base import read_state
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
        clearance: metres the planned path keeps from walls and holes; None for the ball radius
            plus 1 mm.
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
    """

    def __init__(
        self,
        maze: Maze,
        planner=None,
        low=None,
        clearance: float | None = None,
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
        self.maze, self.low = maze, low
        ball_r = _known("ball_radius", ball_radius, low, env)
        self.dt = _known("dt", dt, low, env)
        self.clearance = ball_r + 0.001 if clearance is None else float(clearance)
        self.sight_clearance = 0.5 * ball_r if sight_clearance is None else float(sight_clearance)
        self.graph = self._graph(planner, planner_params or {}, seed)
        self.shortcut = bool(shortcut)
        self.radius, self.goal_tolerance = float(radius), float(goal_tolerance)
        self.early_speed = float(early_speed)
        self.lost_steps, self.stall_steps = int(lost_steps), int(stall_steps)
        self.progress = float(progress)
        self.max_hits, self.hit_window = int(max_hits), int(hit_window)
        self.max_replans = int(max_replans)
        self.path = np.zeros((0, 2))
        self.paths: list[np.ndarray] = []
        self.replan_reasons: list[str] = []
        self._executed: list[np.ndarray] = []
        self._index = 0
        self.goal = np.zeros(2)

    def _graph(self, planner, params: dict, seed: int):
        if planner is None:
            return None
        import planners

        if isinstance(planner, str):
            known = planners.available()
            if planner not in known:
                raise ValueError(f"unknown planner {planner!r}; known: {', '.join(known)}")
            return planners.build(planner, self.maze, clearance=self.clearance, seed=seed,
                                  **params)
        if not hasattr(planner, "plan"):
            raise ValueError(f"planner must be a name, a WaypointGraph or None, got {planner!r}")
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

    # ------------------------------------------------------------------ control
    def reset(self, obs: dict) -> None:
        """Plan from the ball (``achieved_goal``) to ``desired_goal``.

        Raises:
            planners.NoPath: the planner cannot reach the goal.
        """
        self.goal = np.asarray(obs["desired_goal"], dtype=np.float64).copy()
        self.paths, self.replan_reasons, self._executed = [], [], []
        self.low.reset(obs)
        self._plan(np.asarray(obs["achieved_goal"], dtype=np.float64))

    def _plan(self, start: np.ndarray) -> None:
        if self.graph is None:
            path = np.stack([start, self.goal])
        else:
            path = np.asarray(self.graph.plan(start, self.goal, shortcut=self.shortcut), float)
        self.path = path
        self.paths.append(path)
        self._index = 1 if len(path) > 1 else 0
        self._best = np.inf
        self._since_progress = 0
        self._unseen = 0
        self._hits: list[int] = []
        self._steps = 0

    def _replan(self, ball: np.ndarray, reason: str) -> None:
        if self.graph is None or self.replans >= self.max_replans:
            return
        import planners

        try:
            self._plan(ball)
        except (planners.NoPath, ValueError) as exc:
            logger.warning("replan (%s) from %s failed: %s", reason, plain(ball), exc)
            self._since_progress, self._unseen, self._hits = 0, 0, []
            return
        self.replan_reasons.append(reason)
        logger.debug("replanned (%s) from %s", reason, plain(ball))

    def act(self, obs: dict, info: dict | None = None) -> np.ndarray:
        """The action for this step; ``info`` (the env's last step info) lets wall hits count."""
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)
        self._executed.append(ball.copy())
        self._steps += 1
        self._advance(ball, obs)
        reason = self._trigger(ball, info)
        if reason is not None:
            self._replan(ball, reason)
            self._advance(ball, obs)
        return self.low.act(obs, self.waypoint)

    def _advance(self, ball: np.ndarray, obs: dict) -> None:
        last = len(self.path) - 1
        speed = None
        while self._index < last:
            wp = self.path[self._index]
            reached = np.linalg.norm(ball - wp) <= self.radius
            if not reached and self.early_speed > 0:
                if speed is None:
                    speed = float(np.linalg.norm(read_state(obs["observation"], self.dt).vel))
                reached = speed < self.early_speed and self.maze.segment_clear(
                    ball, self.path[self._index + 1], self.clearance)
            if not reached:
                break
            self._index += 1
            self._best, self._since_progress, self._unseen = np.inf, 0, 0

    def _trigger(self, ball: np.ndarray, info: dict | None) -> str | None:
        wp = self.waypoint
        d = float(np.linalg.norm(ball - wp))
        if d < self._best - self.progress:
            self._best, self._since_progress = d, 0
        else:
            self._since_progress += 1
        if self.maze.segment_clear(ball, wp, self.sight_clearance):
            self._unseen = 0
        else:
            self._unseen += 1
        if info is not None and info.get("collisions_step", 0):
            self._hits.append(self._steps)
        self._hits = [s for s in self._hits if s > self._steps - self.hit_window]
        if self._unseen >= self.lost_steps:
            return "lost sight"
        if len(self._hits) >= self.max_hits:
            return "wall hits"
        if self._since_progress >= self.stall_steps:
            return "no progress"
        return None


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
