"""Gym wrappers the library needs around the goal envs of :mod:`maze.env`.

- :class:`MultiLayoutEnv`: each episode on one of several layouts (one policy for many boards);
- :class:`ActionRepeat`: each action held for several 10 ms env steps;
- :class:`ChainedHops`: several short hops of ``LabyrinthLocal-v0`` in one episode, the next goal
  drawn from where the moving ball is.

They read the env's public attributes (``maze``, ``clearance``, ``goal_tolerance``, hop
distances, ``np_random``, ``compute_reward``) and of the layout only ``Maze.segment_clear``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from maze.numbers import plain

__all__ = ["ActionRepeat", "ChainedHops", "MultiLayoutEnv"]


class MultiLayoutEnv(gym.Env):
    """A goal env that plays each episode on one of several layouts of the same env id.

    All sub-envs share the observation layout (no map in the observation), so one policy serves
    every layout. Each reset draws the layout and the sub-env's seed from this env's own
    ``np_random``, so a run's randomness (and its resumption) depends on this generator alone.

    Args:
        envs: the envs, one per layout (unwrapped goal envs of ``maze.env``); closed with this one.
        weights: relative frequency of each layout; uniform when None.
        groups: a group name for each layout (e.g. the config section it came from), so that
            :meth:`set_mix` can weight groups of layouts; None: no groups.
    """

    metadata = {"render_modes": []}

    def __init__(self, envs: Sequence[gym.Env], weights: Sequence[float] | None = None,
                 groups: Sequence[str] | None = None) -> None:
        super().__init__()
        if not envs:
            raise ValueError("MultiLayoutEnv needs at least one env")
        self.envs = list(envs)
        if groups is not None and len(groups) != len(self.envs):
            raise ValueError(f"groups: {len(groups)} names for {len(self.envs)} layouts")
        self.groups = None if groups is None else [str(g) for g in groups]
        shapes = {e.observation_space["observation"].shape for e in self.envs}
        if len(shapes) != 1:
            raise ValueError(f"the layouts' observation shapes differ: {sorted(shapes)} (a map in "
                             f"the observation ties a policy to one layout size)")
        w = np.ones(len(self.envs)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(self.envs),) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(
                f"weights must be {len(self.envs)} non-negative numbers, got {plain(weights)}")
        self.weights = w / w.sum()
        spaces = [e.observation_space for e in self.envs]

        def union(key: str) -> gym.spaces.Box:
            low = np.min([s[key].low for s in spaces], axis=0)
            high = np.max([s[key].high for s in spaces], axis=0)
            return gym.spaces.Box(low, high, dtype=np.float32)

        self.observation_space = gym.spaces.Dict(
            {k: union(k) for k in ("observation", "achieved_goal", "desired_goal")}
        )
        self.action_space = self.envs[0].action_space
        self.max_steps = max(int(e.unwrapped.max_steps) for e in self.envs)
        self.current = self.envs[0]
        self.index = 0

    @property
    def obs_layout(self):
        """The layouts' observation layout (:class:`maze.observation.ObsLayout`; they share
        it)."""
        return self.envs[0].unwrapped.obs_layout

    @property
    def layout_names(self) -> list[str]:
        return [e.unwrapped.maze.name for e in self.envs]

    def set_mix(self, group_weights: Mapping[str, float] | None = None,
                hops: Mapping[str, Any] | None = None) -> None:
        """Changes what the next episodes play (a training curriculum's stage).

        Args:
            group_weights: relative frequency of each group of layouts (``groups``), shared
                evenly among the group's layouts here; groups not named get 0. None keeps the
                weights.
            hops: hop settings for every layout's env
                (:meth:`maze.env.LabyrinthLocalEnv.set_hops` keywords). None keeps them.

        Raises:
            ValueError: without groups, for a negative weight, or when no layout here gets a
                positive weight.
        """
        if group_weights is not None:
            if self.groups is None:
                raise ValueError("set_mix: this env was built without layout groups")
            bad = {g: w for g, w in group_weights.items() if not float(w) >= 0}
            if bad:
                raise ValueError(f"set_mix: negative group weights {plain(bad)}")
            count = {g: self.groups.count(g) for g in set(self.groups)}
            w = np.array([float(group_weights.get(g, 0.0)) / count[g] for g in self.groups])
            if w.sum() <= 0:
                raise ValueError(f"set_mix: no layout here ({sorted(count)}) gets a positive "
                                 f"weight from {plain(dict(group_weights))}")
            self.weights = w / w.sum()
        if hops:
            for env in self.envs:
                env.unwrapped.set_hops(**hops)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.index = int(self.np_random.choice(len(self.envs), p=self.weights))
        self.current = self.envs[self.index]
        obs, info = self.current.reset(seed=int(self.np_random.integers(2**31)), options=options)
        return obs, {**info, "layout": self.index}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.current.step(action)
        return obs, reward, terminated, truncated, {**info, "layout": self.index}

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The sparse reward of the layouts (they share tolerance and penalty; see build_env)."""
        return self.envs[0].unwrapped.compute_reward(achieved_goal, desired_goal, info)

    @property
    def arrival_ends(self) -> bool:
        """Whether the layouts' episodes end on arriving at the goal (``maze.env``)."""
        return bool(getattr(self.envs[0].unwrapped, "arrival_ends", False))

    def goal_arrived(self, achieved_goal, desired_goal):
        """The layouts' vectorised arrival test (``maze.env.LabyrinthEnv.goal_arrived``)."""
        return self.envs[0].unwrapped.goal_arrived(achieved_goal, desired_goal)

    def close(self) -> None:
        for env in self.envs:
            env.close()


class ActionRepeat(gym.Wrapper):
    """Holds each action for ``repeat`` env steps (stopping early when the episode ends).

    The board's actuator and the ball filter out a tilt held for one 10 ms step, so exploration
    noise drawn every step barely moves the ball; held for several steps it does, and the critic
    sees an action's effect. The policy's observation still holds the last four 10 ms steps. A
    controller using such a policy holds its actions as long (``controllers.ddpg``).

    Args:
        env: the goal env.
        repeat: env steps per action (1: no repeat).
    """

    def __init__(self, env: gym.Env, repeat: int) -> None:
        super().__init__(env)
        if int(repeat) != repeat or repeat < 1:
            raise ValueError(f"action_repeat must be a positive integer, got {repeat}")
        self.repeat = int(repeat)
        self.n_env_steps = 0  # env steps taken through this wrapper

    def step(self, action):
        for _ in range(self.repeat):
            obs, reward, terminated, truncated, info = self.env.step(action)
            self.n_env_steps += 1
            if terminated or truncated:
                break
        return obs, reward, terminated, truncated, info


def step_for_goal(env: gym.Env, action, goal) -> tuple[dict, float, bool, dict, bool]:
    """One step of ``env`` scored for a goal a wrapper owns (its chained or tracked goal, not
    the env's): ``(obs, reward, truncated, info, failed)``, the reward the env's
    ``compute_reward`` for ``goal``, ``failed`` a fall off the board or into a hole."""
    obs, _, _, truncated, info = env.step(action)
    reward = float(env.unwrapped.compute_reward(obs["achieved_goal"],
                                                np.asarray(goal, dtype=np.float32), info))
    return obs, reward, bool(truncated), info, bool(info["fell"] or info["hole"])


class ChainedHops(gym.Wrapper):
    """Chains ``hops`` short hops into one episode of ``LabyrinthLocal-v0``.

    When the ball reaches a goal that is not the episode's last, a new goal is drawn at a hop's
    distance in clear line of sight of the ball (walls and holes at the env's clearances) and
    the episode goes on from the moving ball, as a plan follower switches to its next waypoint.
    A policy trained from rest only never sees a ball that arrives at speed; chained hops show
    it.

    With velocity goals (``goal_velocity=True``) the intermediate goals are passed at speed with
    the env's ``moving_goal_share`` (like a plan's waypoints under its speed profile) and the
    last goal of the chain is at rest (the end of a plan).

    The wrapper owns the current goal: it writes it into ``desired_goal`` and recomputes reward
    (the env's ``compute_reward``), ``is_success``, ``distance`` and termination for it; the env's
    own goal is only the first one. Falls and holes still end the episode. Each hop has
    ``hop_steps`` env steps (build the env with a limit of ``hops * hop_steps``).

    Args:
        env: an unwrapped ``maze.env.LabyrinthLocalEnv``.
        hops: goals per episode.
        hop_steps: env steps allowed per hop (truncation).
    """

    def __init__(self, env: gym.Env, hops: int, hop_steps: int) -> None:
        super().__init__(env)
        if int(hops) != hops or hops < 1:
            raise ValueError(f"chain_hops must be a positive integer, got {hops}")
        self.hops, self.hop_steps = int(hops), int(hop_steps)
        self._hop, self._since = 0, 0
        self.goal = np.zeros(self.observation_space["desired_goal"].shape, dtype=np.float64)

    def reset(self, **kwargs):
        self._hop, self._since = 0, 0
        obs, info = self.env.reset(**kwargs)
        base = self.env.unwrapped
        self.goal = np.asarray(obs["desired_goal"], dtype=np.float64).copy()
        if self.hops == 1 and getattr(base, "goal_velocity", False) and \
                "goal_velocity" not in (kwargs.get("options") or {}):
            self.goal[2:] = 0.0  # a chain of one hop ends at rest
            obs = {**obs, "desired_goal": self.goal.astype(np.float32)}
        return obs, info

    def _next_goal(self, ball: np.ndarray) -> np.ndarray | None:
        base = self.env.unwrapped
        last = self._hop + 1 >= self.hops - 1
        if getattr(base, "goal_velocity", False):
            hop = base.draw_hop(ball[:2], moving=False if last else None)
            if hop is None:
                return None
            goal, vel = hop
            return np.concatenate([goal, vel]) if len(self.goal) == 4 else goal
        rng = base.np_random  # position goals: the draws of the position-only skill, as before
        for _ in range(100):
            angle = rng.uniform(0.0, 2.0 * np.pi)
            dist = rng.uniform(base.min_goal_dist, base.max_goal_dist)
            goal = ball[:2] + dist * np.array([np.cos(angle), np.sin(angle)])
            if base.maze.segment_clear(ball[:2], goal, base.clearance):
                return goal
        return None

    def step(self, action):
        base = self.env.unwrapped
        obs, reward, truncated, info, failed = step_for_goal(self.env, action, self.goal)
        self._since += 1
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)
        distance = float(np.linalg.norm(ball[:2] - self.goal[:2]))
        if hasattr(base, "goal_success"):
            reached = bool(base.goal_success(ball, self.goal))
        else:
            reached = distance <= base.goal_tolerance
        success = reached and not failed
        info = {**info, "is_success": success, "distance": distance}
        terminated = failed or success
        if getattr(base, "arrival_ends", False) and distance <= base.goal_tolerance:
            terminated = True  # arrived with the wrong velocity: the hop (and chain) failed
        if success and self._hop < self.hops - 1:
            goal = self._next_goal(ball)
            if goal is not None:
                self._hop, self._since, self.goal = self._hop + 1, 0, goal
                terminated = False
        obs = {**obs, "desired_goal": self.goal.astype(np.float32)}
        if not terminated and self._since >= self.hop_steps:
            truncated = True
        return obs, reward, terminated, truncated and not terminated, info
