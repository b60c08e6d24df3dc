"""Demonstrations: episodes of a teacher (the ``cmpc`` low level) for a learner to start from.

As in DDPG + HER with demonstrations (Nair et al. 2018, "Overcoming Exploration in
Reinforcement Learning with Demonstrations"): a teacher's episodes are collected on the
learner's own training env (the same wrappers, layouts, action repeat and observation), kept in
a *demonstration buffer* of their own (a :class:`rl.replay.HerReplayBuffer`, relabelled the same
way), and every gradient step also samples a minibatch from it: the critic learns from both, and
the actor gets a behaviour-cloning loss on the demonstrated actions, with a Q-filter (the loss
only where the critic rates the teacher's action above the policy's), so the policy may outgrow
the teacher (:meth:`rl.ddpg.DDPG.update`).

A demonstration file (``.npz``) holds the episodes flat with their lengths, and a record of what
they fit: the observation layout, goal and action sizes, the action repeat and the boards (name
and size) they were played on. :func:`load_demos` refuses a file that does not fit the env it is
loaded for, naming the file and the difference (another observation layout, sizes, action
repeat, or a board that the task does not have at that size).

Collecting runs the teacher through the training loop's own episode function
(:func:`rl.train.rollout`): :class:`TeacherPolicy` gives a low level (``act(obs, target_xy,
reference)``) the agent's ``act(obs, goal)``; for a velocity goal ``(x, y, vx, vy)`` it hands the
low level a moving reference along the straight line to the goal that arrives with the goal's
velocity.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from maze.observation import ObsLayout

log = logging.getLogger(__name__)

DEMO_FORMAT = "labyrinth-demos"
DEMO_VERSION = 1
_ARRAYS = ("obs", "achieved_goal", "desired_goal", "action", "reward", "terminated", "lengths",
           "layout")


class DemoError(ValueError):
    """A demonstration file that cannot be read or does not fit the env it is loaded for."""


def _episode_arrays(episodes: Sequence[dict]) -> dict[str, np.ndarray]:
    lengths = np.array([len(ep["action"]) for ep in episodes], dtype=np.int64)
    return {
        "obs": np.concatenate([ep["obs"] for ep in episodes]).astype(np.float32),
        "achieved_goal": np.concatenate([ep["achieved_goal"] for ep in episodes]
                                        ).astype(np.float32),
        "desired_goal": np.concatenate([ep["desired_goal"] for ep in episodes]).astype(np.float32),
        "action": np.concatenate([ep["action"] for ep in episodes]).astype(np.float32),
        "reward": np.concatenate([ep["reward"] for ep in episodes]).astype(np.float32),
        "terminated": np.concatenate([ep["terminated"] for ep in episodes]).astype(bool),
        "lengths": lengths,
        "layout": np.array([int(ep.get("layout", 0)) for ep in episodes], dtype=np.int64),
    }


def save_demos(path: str | Path, episodes: Sequence[dict], *, obs_layout: ObsLayout,
               goal_dim: int, action_dim: int, action_repeat: int,
               boards: Sequence[tuple[str, tuple[float, float]]], teacher: str,
               extra: dict | None = None) -> Path:
    """Writes episodes (:func:`rl.train.rollout`'s dicts, with ``layout`` the index into
    ``boards``) to ``path`` (``.npz``), atomically (a temporary name, then moved over).

    Args:
        path: the file.
        episodes: the episodes.
        obs_layout: the observation layout of the env they were played on.
        goal_dim: goal entries.
        action_dim: action entries.
        action_repeat: env steps each action was held.
        boards: ``(name, (width, height))`` of each layout index, metres.
        teacher: what played them (e.g. ``"cmpc"``).
        extra: plain values to record beside (e.g. the teacher's success rate).
    """
    if not episodes:
        raise ValueError("save_demos: no episodes")
    path = Path(path)
    meta = {"format": DEMO_FORMAT, "version": DEMO_VERSION, "obs_layout": obs_layout.as_dict(),
            "goal_dim": int(goal_dim), "action_dim": int(action_dim),
            "action_repeat": int(action_repeat), "teacher": str(teacher),
            "boards": [[str(n), [float(s[0]), float(s[1])]] for n, s in boards],
            "extra": dict(extra or {})}
    arrays = _episode_arrays(episodes)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def read_demos(path: str | Path) -> tuple[dict, list[dict]]:
    """The record and episodes of a demonstration file, checked for consistency only.

    Raises:
        FileNotFoundError: no such file.
        DemoError: not a demonstration file, or arrays of the wrong shapes (the file named).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"demonstration file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception as err:  # numpy raises several types on a damaged archive
        raise DemoError(f"demonstration file {path}: not a readable .npz ({err})") from err
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (KeyError, ValueError) as err:
        raise DemoError(f"demonstration file {path}: no demonstration record") from err
    if not isinstance(meta, dict) or meta.get("format") != DEMO_FORMAT:
        raise DemoError(f"demonstration file {path}: not a {DEMO_FORMAT} file")
    if meta.get("version") != DEMO_VERSION:
        raise DemoError(f"demonstration file {path}: version {meta.get('version')!r} is not "
                        f"{DEMO_VERSION}")
    missing = [k for k in _ARRAYS if k not in arrays]
    if missing:
        raise DemoError(f"demonstration file {path}: lacks {', '.join(missing)}")
    try:
        layout = ObsLayout.from_dict(meta["obs_layout"])
        goal_dim, action_dim = int(meta["goal_dim"]), int(meta["action_dim"])
    except (KeyError, TypeError, ValueError) as err:
        raise DemoError(f"demonstration file {path}: bad record ({err})") from err
    lengths = arrays["lengths"]
    n, steps = len(lengths), int(lengths.sum())
    want = {"obs": (steps + n, layout.size), "achieved_goal": (steps + n, goal_dim),
            "desired_goal": (steps, goal_dim), "action": (steps, action_dim),
            "reward": (steps,), "terminated": (steps,), "layout": (n,)}
    for key, shape in want.items():
        if tuple(arrays[key].shape) != shape:
            raise DemoError(f"demonstration file {path}: {key} has shape "
                            f"{tuple(arrays[key].shape)}, its record says {shape} "
                            f"({n} episodes, {steps} steps, observation of {layout.size})")
    if n == 0 or (lengths < 1).any():
        raise DemoError(f"demonstration file {path}: no episodes, or an empty one")
    if not all(np.isfinite(arrays[k]).all() for k in ("obs", "achieved_goal", "desired_goal",
                                                       "action", "reward")):
        raise DemoError(f"demonstration file {path}: holds NaN or inf")
    episodes = []
    o = s = 0
    for i, length in enumerate(lengths.tolist()):
        episodes.append({
            "obs": arrays["obs"][o:o + length + 1],
            "achieved_goal": arrays["achieved_goal"][o:o + length + 1],
            "desired_goal": arrays["desired_goal"][s:s + length],
            "action": arrays["action"][s:s + length],
            "reward": arrays["reward"][s:s + length],
            "terminated": arrays["terminated"][s:s + length],
            "layout": int(arrays["layout"][i]),
        })
        o += length + 1
        s += length
    return meta, episodes


def load_demos(path: str | Path, *, obs_layout: ObsLayout, goal_dim: int, action_dim: int,
               action_repeat: int, boards: Sequence[tuple[str, tuple[float, float]]] | None = None,
               ) -> tuple[dict, list[dict]]:
    """The episodes of a demonstration file made for this env.

    Args:
        path: the file.
        obs_layout: the training env's observation layout.
        goal_dim: its goal entries.
        action_dim: its action entries.
        action_repeat: its action repeat.
        boards: its boards ``(name, (width, height))``; each demonstration's board must be
            among them at the same size (None: not checked).

    Raises:
        DemoError: naming the file and what differs.
    """
    meta, episodes = read_demos(path)
    theirs = ObsLayout.from_dict(meta["obs_layout"])
    diff = theirs.differences(obs_layout)
    if diff:
        raise DemoError(f"demonstration file {path} was recorded with another observation than "
                        f"the env's: {'; '.join(diff)}")
    for key, want in (("goal_dim", goal_dim), ("action_dim", action_dim),
                      ("action_repeat", action_repeat)):
        if int(meta[key]) != int(want):
            raise DemoError(f"demonstration file {path}: {key} {meta[key]} does not match the "
                            f"env's {want}")
    if boards is not None:
        sizes = {str(n): (float(s[0]), float(s[1])) for n, s in boards}
        recorded = meta.get("boards") or []
        used = sorted({ep["layout"] for ep in episodes})
        for i in used:
            if not 0 <= i < len(recorded):
                raise DemoError(f"demonstration file {path}: episode board index {i} is not in "
                                f"its record of {len(recorded)} boards")
            name, size = recorded[i]
            if name not in sizes:
                raise DemoError(f"demonstration file {path}: board {name!r} is not a board of "
                                f"this task")
            if not all(math.isclose(a, b, abs_tol=1e-9) for a, b in zip(size, sizes[name],
                                                                         strict=True)):
                raise DemoError(
                    f"demonstration file {path}: board {name!r} was {size[0]:g} x {size[1]:g} m "
                    f"when recorded, the task's is {sizes[name][0]:g} x {sizes[name][1]:g} m")
    return meta, episodes


def fill_buffer(buffer, agent, episodes: Sequence[dict]) -> int:
    """Stores demonstration episodes in a replay buffer and in the agent's normaliser
    statistics; returns the transitions stored."""
    n = 0
    for ep in episodes:
        buffer.store_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"], ep["action"],
                             ep["reward"], ep["terminated"])
        agent.observe_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"])
        n += len(ep["action"])
    return n


# ---------------------------------------------------------------------------- the teacher
def hop_reference(ball, speed: float, goal, goal_vel, max_speed: float, max_accel: float,
                  dt: float, h: int, creep_speed: float = 0.02, creep_distance: float = 0.01):
    """A reference from the ball along a straight line to ``goal`` that arrives with velocity
    ``goal_vel`` (m/s; zero: at rest) and, when moving, goes on along it.

    A moving goal is approached along its velocity's direction (the last ``min(30 %, 2 cm)``
    of the way), so the reference's velocity at the goal is the goal's. The speed never exceeds
    ``max_speed`` nor what still brakes at ``max_accel`` to the goal's speed at the goal; a goal
    at rest is entered at ``creep_speed`` within ``creep_distance`` (a velocity-goal success
    needs the ball within 2.5 cm/s of rest there).
    (:class:`controllers.reference.PathReference` samples it.)
    """
    from controllers.reference import PathReference

    ball, goal = np.asarray(ball, float), np.asarray(goal, float)
    gv = np.asarray(goal_vel, float)
    v_goal = float(np.hypot(*gv))
    d = float(np.hypot(*(goal - ball)))
    moving = v_goal > 1e-6
    if moving:
        u = gv / v_goal
        lead_in = min(0.3 * d, 0.02)
        path = np.array([ball, goal - lead_in * u, goal, goal + u * max(0.05, v_goal * h * dt)])
    else:
        path = np.array([ball, goal])
    d_goal = float(np.hypot(*np.diff(path[:3] if moving else path, axis=0).T).sum())

    def speed_at(s):
        s = np.asarray(s, dtype=float)
        brake = np.sqrt(v_goal ** 2 + 2.0 * max_accel * np.maximum(d_goal - s, 0.0))
        return np.minimum(max_speed, np.where(s <= d_goal, brake, v_goal))

    ref = PathReference(path, speed_at, dt, creep_speed=0.0 if moving else creep_speed,
                        creep_distance=0.0 if moving else creep_distance)
    return ref.reference(h, speed_now=speed)


class TeacherPolicy:
    """A low level (``act(obs, target_xy, reference)``) in the agent's place (``act(obs, goal,
    deterministic)``) on a goal env, for :func:`rl.train.rollout`.

    It is handed a straight reference to the goal (:func:`hop_reference`), or, where the
    layout's env follows a plan behind the plan follower (:class:`rl.tracking.FollowerGoals`),
    the follower's own reference, as at run time.

    Args:
        low: the low level (e.g. a ``cmpc`` controller).
        env: the training env (one env, possibly over several layouts): the low level is given
            the current layout's geometry before each action.
        horizon: reference steps handed over (the low level's horizon).
        max_speed: the reference's cruise speed, m/s.
        max_accel: the reference's acceleration, m/s^2.
        hold: env steps each action is held (the env's action repeat): the reference advances by
            ``hold`` steps per action.
    """

    def __init__(self, low, env, horizon: int = 30, max_speed: float = 0.25,
                 max_accel: float = 0.3, hold: int = 1) -> None:
        self.low, self.env = low, env
        self.horizon, self.max_speed, self.max_accel = int(horizon), float(max_speed), float(
            max_accel)
        self.hold = int(hold)
        self._geometry = None
        self.layout: ObsLayout = env.unwrapped.obs_layout if hasattr(
            env.unwrapped, "obs_layout") else ObsLayout()

    def _current(self):
        """The env of the layout being played (a MultiLayoutEnv's current one)."""
        base = self.env.unwrapped
        cur = getattr(base, "current", None)
        return cur if cur is not None else self.env

    def _current_maze(self):
        return self._current().unwrapped.maze

    def _follower_reference(self):
        """The plan follower's reference where the layout's env follows a plan
        (:class:`rl.tracking.FollowerGoals`), else None."""
        env = self._current()
        while env is not None:
            if isinstance(getattr(type(env), "reference", None), property):
                return env.reference
            env = getattr(env, "env", None)
        return None

    def act(self, obs: np.ndarray, goal: np.ndarray, deterministic: bool = True) -> np.ndarray:
        del deterministic
        m = self._current_maze()
        if self._geometry is not m.geometry:
            self._geometry = m.geometry
            if hasattr(self.low, "set_geometry"):
                self.low.set_geometry(m.geometry)
        obs = np.asarray(obs, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        ball = obs[self.layout.slice("ball")]
        v = self.layout.velocities(obs)[-1]
        gv = goal[2:4] if len(goal) >= 4 else np.zeros(2)
        dt = float(self.layout.dt)
        ref = self._follower_reference()
        if ref is None:
            ref = hop_reference(ball, float(np.hypot(*v)), goal[:2], gv, self.max_speed,
                                self.max_accel, dt, self.horizon)
        return np.asarray(self.low.act({"observation": obs}, goal[:2], reference=ref),
                          dtype=np.float32)


def boards_of(env) -> list[tuple[str, tuple[float, float]]]:
    """``(name, (width, height))`` of each layout of a training env (one env, or a
    :class:`maze.wrappers.MultiLayoutEnv`)."""
    base = env.unwrapped
    envs = getattr(base, "envs", None) or [base]
    return [(e.unwrapped.maze.name, tuple(float(v) for v in e.unwrapped.maze.size_m))
            for e in envs]


def collect_demos(env, teacher, n_episodes: int, max_steps: int, seed: int = 0,
                  successes_only: bool = False, max_tries: int | None = None
                  ) -> tuple[list[dict], dict[str, Any]]:
    """Episodes of ``teacher`` (``act(obs, goal, deterministic)``) on ``env``, seeded.

    Args:
        env: the training env (its wrappers as the learner's).
        teacher: e.g. a :class:`TeacherPolicy`.
        n_episodes: episodes to keep.
        max_steps: agent steps per episode at most.
        seed: the env's first reset.
        successes_only: keep only successful episodes (Nair et al. keep every demonstration;
            the Q-filter sorts them).
        max_tries: episodes played at most (default ``4 * n_episodes``).

    Returns:
        The episodes (each with its ``layout`` index) and ``{"played", "success_rate"}``.
    """
    from rl.train import rollout

    env.reset(seed=int(seed))
    base = env.unwrapped
    kept: list[dict] = []
    played = ok = 0
    limit = max_tries if max_tries is not None else 4 * int(n_episodes)
    while len(kept) < n_episodes and played < limit:
        if hasattr(teacher.low, "reset"):
            teacher.low.reset(None)
        ep = rollout(env, teacher, True, max_steps)
        ep["layout"] = int(getattr(base, "index", 0))
        played += 1
        ok += bool(ep["success"])
        if bool(ep["success"]) or not successes_only:
            kept.append(ep)
    log.info("demonstrations: %d kept of %d played, teacher success %.2f", len(kept), played,
             ok / max(played, 1))
    return kept, {"played": played, "success_rate": ok / max(played, 1)}
