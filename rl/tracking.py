"""Tracking the plan follower's own reference: the learned low level trained where it acts.

Behind a planner the low level is handed a moving reference (:class:`controllers.PlanFollower`:
the plan, its speed profile, the safe corridor and the racing line). A policy trained on hops
to goals 1.5-10 cm away is asked there for something it never saw: to stay within a few
millimetres of a line that passes 1-2 mm from a hole's edge, at the line's pace.
:class:`FollowerGoals` makes that the task: an episode follows a stretch of a board's plan
behind the same plan follower the benchmarks use, and every ``ahead_steps`` env steps (one agent
step, with the action repeat) the goal becomes the reference's point and velocity
``ahead_steps`` steps on (:func:`controllers.ddpg.ahead_goal`, the goal the ``ddpg``
controller hands a tracking policy at run time): where the ball should be when the policy next
chooses. The reference starts from the ball's place and ``boost`` m/s faster than the ball
(the low level's ``reference_boost``, which the follower adds), capped by the speed profile,
so the goal asks for a little more speed than the ball has until it runs at the plan's pace:
with a velocity tolerance under the boost a ball that idles or crawls misses it
(``task=track_follow``). The step's reward
is the env's sparse one for that goal (position within its tolerance, velocity within its
velocity tolerance); a fall ends the episode (costly in the replay: :func:`rl.replay.fail_reward`).
Hindsight relabelling with the next position (``strategy: next``) gives the same one-step goals
from the ball's own motion. An episode succeeds when the ball reaches the stretch's end.

The follower's reference is kept in :attr:`FollowerGoals.reference`, so that a base low level
(``cmpc`` of a residual policy, or the demonstrating teacher: :class:`rl.demos.TeacherPolicy`)
is handed the same reference as at run time.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from controllers.ddpg import ahead_goal
from maze.wrappers import step_for_goal

START_TRIES = 20  # starts drawn until one keeps the plan's wall clearance
END_TOLERANCE = 0.01  # m: a ball this close to the stretch's end has followed it


class _ReferenceTap:
    """A low level that only keeps the reference it is handed (the follower's), acting 0."""

    max_tilt = None

    def __init__(self, ball_radius: float, dt: float, boost: float) -> None:
        self.ball_radius, self.dt = float(ball_radius), float(dt)
        self.reference_boost = float(boost)  # (PlanFollower: the reference starts this faster)
        self.reference = None

    def reset(self, obs) -> None:
        del obs
        self.reference = None

    def act(self, obs, target_xy, reference=None) -> np.ndarray:
        del obs, target_xy
        self.reference = reference
        return np.zeros(2)


class _PlanStretch:
    """The follower's planner for one episode: the stretch of the hop path from the ball's
    place on it to the episode's end point (a replan starts from the ball's place again); any
    other attribute is the board's planner's (its C-space makes the corridor)."""

    def __init__(self, graph, hops) -> None:
        self.graph, self.hops = graph, hops
        self.s_end = 0.0

    def plan(self, start_xy, goal_xy, shortcut: bool = False) -> np.ndarray:
        del goal_xy, shortcut
        start = np.asarray(start_xy, dtype=float)[:2]
        s0 = self.hops.locate(start)
        inner = self.hops.path[(self.hops.s > s0 + 1e-6) & (self.hops.s < self.s_end - 1e-6)]
        end = self.hops.at(self.s_end)[0]
        return np.vstack([start[None], inner, end])

    def __getattr__(self, name: str):
        if name in ("graph", "hops"):  # (not yet set: unpickling)
            raise AttributeError(name)
        return getattr(self.graph, name)


class FollowerGoals(gym.Wrapper):
    """Episodes behind the plan follower on a stretch of a plan; the goal: its reference.

    The env must be a :class:`maze.env.LabyrinthLocalEnv` with velocity goals and a
    ``hop_path`` (the plan, e.g. the ``course`` planner's path through the board's course): the
    ball starts at rest at a point of the plan, and the episode's end point lies ``stretch``
    metres further along it (or at its end). The follower follows that stretch of the plan
    (its corridor and racing line made with ``graph``'s C-space) and hands over its reference
    every env step (:attr:`reference`); every ``ahead_steps`` steps the goal in
    ``desired_goal`` becomes the reference's point ``ahead_steps`` steps on. The wrapper owns
    reward (the env's, for the current goal), ``is_success`` (the ball within
    ``END_TOLERANCE`` of the stretch's end: the episode is then truncated) and termination (a
    fall or a hole only); the episode is also truncated when the ball is more than ``behind``
    metres from its goal, or after ``max_steps`` env steps.

    Args:
        env: the unwrapped env (see above).
        graph: the board's planner (a ``WaypointGraph`` of ``env``'s maze, e.g. ``course``'s).
        stretch: metres of plan an episode follows.
        ahead_steps: env steps between goals, and how far on the line the goal is (the action
            repeat: the policy chooses every ``ahead_steps`` steps).
        max_steps: env steps an episode may last.
        boost: m/s faster than the ball the reference starts (see above).
        behind: metres between the ball and its goal that end the episode.
        follow: keyword arguments of :class:`controllers.PlanFollower`.

    Raises:
        ValueError: an env without velocity goals or a ``hop_path``, or a bad number.
    """

    def __init__(self, env: gym.Env, graph, stretch: float, ahead_steps: int, max_steps: int,
                 boost: float = 0.03, behind: float = 0.03, follow: dict | None = None) -> None:
        from controllers import PlanFollower

        super().__init__(env)
        base = env.unwrapped
        if not getattr(base, "goal_velocity", False) or getattr(base, "hop_path", None) is None:
            raise ValueError("FollowerGoals needs a LabyrinthLocalEnv with goal_velocity=True "
                             "and a hop_path (the plan it follows)")
        for key, v in (("stretch", stretch), ("behind", behind), ("boost", boost)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"{key} must be a positive number of metres, got {v!r}")
        for key, v in (("ahead_steps", ahead_steps), ("max_steps", max_steps)):
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ValueError(f"{key} must be a positive integer, got {v!r}")
        self.stretch, self.ahead_steps, self.max_steps = float(stretch), int(ahead_steps), \
            int(max_steps)
        self.behind = float(behind)
        self.boost = float(boost)
        self.tap = _ReferenceTap(base.board.ball.radius, base.dt, self.boost)
        self.planner = _PlanStretch(graph, base.hop_path)
        self.follower = PlanFollower(maze=base.maze, planner=self.planner, low=self.tap,
                                     speed_profile=True, env=base, **dict(follow or {}))
        self.goal = np.zeros(4)
        self.end = np.zeros(2)
        self._steps = 0

    @property
    def reference(self):
        """The follower's reference of the last step (a :class:`controllers.cmpc.Reference`)."""
        return self.tap.reference

    def _follow(self, obs: dict) -> None:
        self.follower.act({**obs, "desired_goal": self.end.astype(np.float32)})

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        base = self.env.unwrapped
        wall = base.maze.clearances(base.board.ball.radius)[0]
        for _ in range(START_TRIES):  # a start the follower's corridor holds (not in a gate)
            if float(base.maze.geometry.wall_distance(obs["achieved_goal"][:2])) >= wall:
                break
            obs, info = self.env.reset()
        path = base.hop_path
        start = path.where
        self.planner.s_end = min(start + self.stretch, path.length)
        self.end = path.at(self.planner.s_end)[0][0].copy()
        self.follower.reset({**obs, "desired_goal": self.end.astype(np.float32)})
        path.where = start
        self._follow(obs)
        self._steps = 0
        self.goal = ahead_goal(self.reference, self.ahead_steps)
        return {**obs, "desired_goal": self.goal.astype(np.float32)}, info

    def step(self, action):
        obs, reward, _, info, failed = step_for_goal(self.env, action, self.goal)
        self._steps += 1
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)
        done = not failed and float(np.hypot(*(ball[:2] - self.end))) <= END_TOLERANCE
        info = {**info, "is_success": done, "tracked": reward == 0.0 and not failed,
                "distance": float(np.hypot(*(ball[:2] - self.goal[:2])))}
        if not failed:
            self._follow(obs)
            if self._steps % self.ahead_steps == 0:
                self.goal = ahead_goal(self.reference, self.ahead_steps)
        lost = float(np.hypot(*(ball[:2] - self.goal[:2]))) > self.behind
        truncated = not failed and (done or lost or self._steps >= self.max_steps)
        obs = {**obs, "desired_goal": self.goal.astype(np.float32)}
        return obs, reward, failed, truncated, info
