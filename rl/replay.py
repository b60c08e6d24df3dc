"""Episode-structured replay buffer with hindsight experience replay (HER).

Hindsight relabelling (reference, section 2.3.1, "Hindsight Experience Replay") replays a stored
transition with its goal replaced by a goal the ball actually reached, and recomputes the sparse
reward for that goal. The reference controller (reference, section 4.2.4) used an aggressive form:
every transition relabelled with the ball's *next* position and a full reward; this buffer offers
that as strategy ``"next"`` next to the usual ``"future"`` and ``"final"``.

Storage is preallocated per episode slot, ``(capacity, T + 1, dim)`` for observations and achieved
goals and ``(capacity, T, dim)`` for goals, actions, rewards and termination flags, with each
slot's length kept so that episodes that end early are handled. A slot is written whole by
:meth:`HerReplayBuffer.store_episode`, and samples only ever read ``t < length`` of a slot, so a
buffer that wraps around never mixes two episodes (stale data beyond a short episode's length is
never read).
"""

from __future__ import annotations

import json
import logging
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from maze.files import atomic_file

log = logging.getLogger(__name__)

RewardFn = Callable[[np.ndarray, np.ndarray, dict], np.ndarray]
"""``compute_reward(achieved (B, goal_dim), desired (B, goal_dim), info) -> (B,)`` rewards."""

STRATEGIES = ("next", "future", "final", "none")
SUCCESS_REWARD = 0.0
"""The sparse reward of a success (``-1`` otherwise); used to recompute done flags."""


class CheckpointError(ValueError):
    """A checkpoint or replay file that cannot be read or does not fit the object loading it."""


@dataclass(frozen=True)
class Batch:
    """A minibatch of transitions, ``B`` rows each.

    Attributes:
        obs: observations ``(B, obs_dim)`` float32.
        goal: goals, relabelled where ``relabelled`` is set, ``(B, goal_dim)`` float32.
        action: actions ``(B, action_dim)`` float32.
        reward: rewards for ``goal``, ``(B,)`` float32.
        next_obs: next observations ``(B, obs_dim)`` float32.
        done: 1.0 where the transition ends the episode for ``goal`` (no bootstrapping), ``(B,)``.
        relabelled: which rows got a hindsight goal, ``(B,)`` bool.
        episode: buffer slot of each row, ``(B,)`` int.
        t: step index within the episode, ``(B,)`` int.
    """

    obs: np.ndarray
    goal: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    done: np.ndarray
    relabelled: np.ndarray
    episode: np.ndarray
    t: np.ndarray


class HerReplayBuffer:
    """Preallocated ring buffer of whole episodes with hindsight goal relabelling.

    Args:
        capacity: number of episodes kept; the oldest is overwritten when full.
        max_episode_steps: longest episode ``T`` (steps); longer episodes are refused.
        obs_dim: observation features.
        goal_dim: goal (achieved and desired) features.
        action_dim: action components.
        compute_reward: the env's vectorised reward, ``env.unwrapped.compute_reward``. It is called
            once per :meth:`sample` on the relabelled rows, with ``info={}`` (rewards must depend
            on the achieved and desired goals only).
        strategy: ``"future"`` (a goal achieved later in the same episode, ``achieved[t']`` with
            ``t' >= t + 1``), ``"final"`` (the episode's last achieved goal), ``"next"`` (the
            achieved goal right after the transition, ``achieved[t + 1]``, which always earns
            the success reward) or ``"none"``.
        k: relabelled goals per original one; the relabel ratio is ``1 - 1 / (1 + k)`` (k = 4 ->
            0.8), for ``"next"`` too. The reference's "replay every experience once more with the
            next position" corresponds to ``k = 1`` (ratio 0.5).
        relabel_ratio: explicit share of relabelled rows in ``[0, 1]``; overrides ``k``.
        done_on_success: the env terminates an episode on success, so a relabelled transition is
            terminal when its recomputed reward is the success reward (0). Transitions the env
            terminated (success or failure, e.g. the ball fell into a hole) stay terminal under
            any goal. With ``False`` only the env's own terminations are terminal.
        compute_done: optional ``(achieved (B, goal_dim), desired (B, goal_dim)) -> (B,)``
            bool: where it is True a relabelled transition also ends its episode (an env whose
            episode ends on arriving at the goal whatever the velocity, ``arrival_ends``).
        rng: random generator for sampling (fresh entropy when None).
    """

    def __init__(
        self,
        capacity: int,
        max_episode_steps: int,
        obs_dim: int,
        goal_dim: int,
        action_dim: int,
        compute_reward: RewardFn,
        *,
        strategy: str = "future",
        k: int = 4,
        relabel_ratio: float | None = None,
        done_on_success: bool = True,
        compute_done: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        fail_reward: float | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown HER strategy {strategy!r}; expected one of {STRATEGIES}")
        if capacity <= 0 or max_episode_steps <= 0:
            raise ValueError(
                f"capacity and max_episode_steps must be positive, got {capacity}, "
                f"{max_episode_steps}"
            )
        if k < 0:
            raise ValueError(f"HER k must be >= 0, got {k}")
        if relabel_ratio is not None and not 0.0 <= relabel_ratio <= 1.0:
            raise ValueError(f"relabel_ratio must lie in [0, 1], got {relabel_ratio}")
        self.capacity = int(capacity)
        self.max_episode_steps = T = int(max_episode_steps)
        self.obs_dim, self.goal_dim, self.action_dim = int(obs_dim), int(goal_dim), int(action_dim)
        self.compute_reward = compute_reward
        self.strategy = strategy
        self.k = int(k)
        if strategy == "none":
            self.relabel_ratio = 0.0
        elif relabel_ratio is not None:
            self.relabel_ratio = float(relabel_ratio)
        else:
            self.relabel_ratio = 1.0 - 1.0 / (1.0 + self.k)
        self.done_on_success = bool(done_on_success)
        self.compute_done = compute_done
        if fail_reward is not None and not (np.isfinite(fail_reward) and fail_reward <= 0):
            raise ValueError(f"fail_reward must be a finite number <= 0 or None, got "
                             f"{fail_reward!r}")
        self.fail_reward = None if fail_reward is None else float(fail_reward)
        self.rng = rng if rng is not None else np.random.default_rng()

        C = self.capacity
        self.obs = np.zeros((C, T + 1, self.obs_dim), dtype=np.float32)
        self.achieved_goal = np.zeros((C, T + 1, self.goal_dim), dtype=np.float32)
        self.desired_goal = np.zeros((C, T, self.goal_dim), dtype=np.float32)
        self.action = np.zeros((C, T, self.action_dim), dtype=np.float32)
        self.reward = np.zeros((C, T), dtype=np.float32)
        self.terminated = np.zeros((C, T), dtype=bool)
        self.lengths = np.zeros(C, dtype=np.int64)
        self.pos = 0  # next slot to write
        self.n_episodes = 0  # filled slots
        self.n_stored_total = 0  # episodes ever stored (identifies a buffer's version on disk)

    def __len__(self) -> int:
        """Number of stored episodes."""
        return self.n_episodes

    @property
    def n_transitions(self) -> int:
        """Number of stored transitions (sum of the stored episodes' lengths)."""
        return int(self.lengths[: self.n_episodes].sum())

    def config(self) -> dict:
        """Plain description of the buffer (for logging hyperparameters)."""
        return {
            "capacity": self.capacity,
            "max_episode_steps": self.max_episode_steps,
            "strategy": self.strategy,
            "k": self.k,
            "relabel_ratio": self.relabel_ratio,
            "done_on_success": self.done_on_success,
            **({"fail_reward": self.fail_reward} if self.fail_reward is not None else {}),
        }

    def store_episode(
        self,
        obs: np.ndarray,
        achieved_goal: np.ndarray,
        desired_goal: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
    ) -> int:
        """Stores one episode of ``L`` steps (``1 <= L <= T``) in the next slot.

        Args:
            obs: observations ``(L + 1, obs_dim)``, the last one after the final step.
            achieved_goal: achieved goals ``(L + 1, goal_dim)``.
            desired_goal: goals ``(L, goal_dim)``, or one goal ``(goal_dim,)`` for the episode.
            action: actions ``(L, action_dim)``.
            reward: env rewards ``(L,)``.
            terminated: env termination flags ``(L,)`` (truncation by a time limit is not one).

        Returns:
            The slot written.
        """
        action = np.asarray(action, dtype=np.float32)
        L = len(action)
        if not 1 <= L <= self.max_episode_steps:
            raise ValueError(
                f"episode of {L} steps does not fit the buffer's max_episode_steps="
                f"{self.max_episode_steps}"
            )
        desired_goal = np.asarray(desired_goal, dtype=np.float32)
        if desired_goal.ndim == 1:
            desired_goal = np.broadcast_to(desired_goal, (L, self.goal_dim))
        expected = {
            "obs": (np.asarray(obs), (L + 1, self.obs_dim)),
            "achieved_goal": (np.asarray(achieved_goal), (L + 1, self.goal_dim)),
            "desired_goal": (desired_goal, (L, self.goal_dim)),
            "action": (action, (L, self.action_dim)),
            "reward": (np.asarray(reward), (L,)),
            "terminated": (np.asarray(terminated), (L,)),
        }
        for name, (array, shape) in expected.items():
            if array.shape != shape:
                raise ValueError(f"store_episode: {name} has shape {array.shape}, expected {shape}")
        i = self.pos
        self.obs[i, : L + 1] = obs
        self.achieved_goal[i, : L + 1] = achieved_goal
        self.desired_goal[i, :L] = desired_goal
        self.action[i, :L] = action
        self.reward[i, :L] = reward
        self.terminated[i, :L] = terminated
        self.lengths[i] = L
        self.pos = (i + 1) % self.capacity
        self.n_episodes = min(self.n_episodes + 1, self.capacity)
        self.n_stored_total += 1
        return i

    def sample(self, batch_size: int) -> Batch:
        """Samples ``batch_size`` transitions uniformly over stored transitions, with HER.

        Rewards and done flags of the relabelled rows are recomputed in one call of
        ``compute_reward``; the other rows keep the env's reward and termination flag.
        """
        if self.n_episodes == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        rng = self.rng
        lengths = self.lengths[: self.n_episodes]
        ends = np.cumsum(lengths)
        flat = rng.integers(ends[-1], size=batch_size)
        ep = np.searchsorted(ends, flat, side="right")
        t = flat - (ends[ep] - lengths[ep])
        L = lengths[ep]

        goal = self.desired_goal[ep, t].copy()
        reward = self.reward[ep, t].copy()
        done = self.terminated[ep, t].copy()
        relabel = rng.random(batch_size) < self.relabel_ratio
        if self.strategy != "none" and relabel.any():
            if self.strategy == "next":
                goal_t = t + 1
            elif self.strategy == "final":
                goal_t = L
            else:  # future: uniform over the achieved goals from t + 1 to L inclusive
                goal_t = t + 1 + (rng.random(batch_size) * (L - t)).astype(np.int64)
            e, tr = ep[relabel], t[relabel]
            goal[relabel] = self.achieved_goal[e, goal_t[relabel]]
            new_reward = np.asarray(
                self.compute_reward(self.achieved_goal[e, tr + 1], goal[relabel], {}),
                dtype=np.float32,
            )
            if new_reward.shape != (len(e),):
                raise ValueError(
                    f"compute_reward returned shape {new_reward.shape}, expected ({len(e)},)"
                )
            # A terminated transition is its episode's last, and every hindsight goal for it is
            # the final achieved goal: it stays terminal, whether the env ended on a success or
            # on a failure such as a fall.
            new_success = new_reward == SUCCESS_REWARD
            reward[relabel] = new_reward
            done[relabel] = self.terminated[e, tr] | (self.done_on_success & new_success)
            if self.compute_done is not None:
                done[relabel] |= np.asarray(
                    self.compute_done(self.achieved_goal[e, tr + 1], goal[relabel]), dtype=bool)
        else:
            relabel[:] = False
        if self.fail_reward is not None:
            # An episode that ended on a failure (a fall: terminated without the success reward)
            # achieved nothing, whatever goal it is replayed with: its last step is worth
            # fail_reward (e.g. -1 / (1 - gamma), never reaching), not the -1 of one more step,
            # which would make falling cheaper than going on.
            fell = self.terminated[ep, t] & (self.reward[ep, t] < SUCCESS_REWARD - 0.5)
            reward[fell] = self.fail_reward
            done[fell] = True
        return Batch(
            obs=self.obs[ep, t],
            goal=goal,
            action=self.action[ep, t],
            reward=reward,
            next_obs=self.obs[ep, t + 1],
            done=done.astype(np.float32),
            relabelled=relabel,
            episode=ep,
            t=t,
        )

    _ARRAYS = ("obs", "achieved_goal", "desired_goal", "action", "reward", "terminated", "lengths")

    def save(self, path: str | Path, generation: int | None = None) -> None:
        """Writes the stored episodes, positions and sampling RNG state to an ``.npz`` file.

        The file appears complete or not at all (:func:`maze.files.atomic_file`), so a run
        killed while saving leaves the previous file intact.

        Args:
            path: the file.
            generation: the checkpoint generation the file belongs to (recorded in it, checked
                by :meth:`load` against the checkpoint that names it).
        """
        path = Path(path)
        n = self.n_episodes
        meta = {
            **self.config(),
            "obs_dim": self.obs_dim,
            "goal_dim": self.goal_dim,
            "action_dim": self.action_dim,
            "pos": self.pos,
            "n_episodes": n,
            "n_stored_total": self.n_stored_total,
            "rng_state": self.rng.bit_generator.state,
            "generation": generation,
        }
        arrays = {name: getattr(self, name)[:n] for name in self._ARRAYS}
        with atomic_file(path, "wb") as f:
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)

    def load(self, path: str | Path) -> dict:
        """Restores a buffer written by :meth:`save` into this one (same shapes required).

        Returns:
            The file's metadata (``generation``: the checkpoint generation it belongs to, None
            for files written without one).

        Raises:
            CheckpointError: the file is unreadable or its shapes differ from this buffer's.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"replay buffer file {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {name: data[name] for name in self._ARRAYS}
        except (zipfile.BadZipFile, OSError, KeyError, ValueError, EOFError) as err:
            raise CheckpointError(
                f"replay buffer {path}: not a readable buffer file ({err})"
            ) from err
        for key in ("capacity", "max_episode_steps", "obs_dim", "goal_dim", "action_dim"):
            if meta[key] != getattr(self, key):
                raise CheckpointError(
                    f"replay buffer {path}: {key} {meta[key]} does not match the buffer's "
                    f"{getattr(self, key)}"
                )
        for key in ("strategy", "k", "relabel_ratio", "done_on_success"):
            if meta[key] != getattr(self, key):
                log.warning("replay buffer %s: keeping %s=%r (file has %r)", path, key,
                            getattr(self, key), meta[key])
        n = int(meta["n_episodes"])
        for name in self._ARRAYS:
            target = getattr(self, name)
            target[...] = 0
            target[:n] = arrays[name]
        self.n_episodes = n
        self.pos = int(meta["pos"])
        self.n_stored_total = int(meta["n_stored_total"])
        self.rng.bit_generator.state = meta["rng_state"]
        return meta
