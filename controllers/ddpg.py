"""A learnt low-level controller: our DDPG policy (reference, section 4.2.4).

The policy is goal-conditioned (a universal value function approximator): it reads the env's
observation vector and a goal, here the current waypoint. It is trained on the local task
(``LabyrinthLocal-v0``: short hops in line of sight) by
``python -m experiments.train task=local export=checkpoints/ddpg_local.pt``, which writes
``checkpoints/ddpg_local.pt``; another file is picked with ``controller.checkpoint=<file.pt>``.

A checkpoint is checked before it acts: its checksum (:mod:`rl.checkpoint`), and its
observation, goal and action sizes against the env's. A policy trained without the map acts on
an env that appends one (the map-free entries come first); any other size difference is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers.base import HISTORY, Controller, Physics

DEFAULT_CHECKPOINT = "checkpoints/ddpg_local.pt"
ROOT = Path(__file__).resolve().parents[1]  # the project root, where checkpoints/ lives
TRAIN_COMMAND = f"python -m experiments.train task=local export={DEFAULT_CHECKPOINT}"
MAP_FREE_OBS = 4 * HISTORY  # ball positions and board tilts, before any map entries


class MissingCheckpoint(FileNotFoundError):
    """No policy checkpoint where the ddpg controller looks for one."""


class DdpgController(Controller):
    """Act with a trained DDPG actor (deterministic, no exploration noise).

    A policy trained with an action repeat (``task.action_repeat`` of ``experiments.train``)
    chose a tilt every few env steps; it is run the same way here: the action is held for
    ``action_repeat`` steps, and chosen afresh earlier when the target changes.

    Args:
        physics: the board's physics (only ``max_tilt`` and ``dt`` matter: the policy acts in
            action units directly).
        checkpoint: path of a ``rl.DDPG`` checkpoint (``.pt``). A relative path that does not
            exist from the working directory is also looked up from the project root.
        action_repeat: env steps each action is held; None takes the checkpoint's
            ``extra["action_repeat"]`` (1 when absent).
        env: the env the policy will act on; its observation, goal and action shapes are
            checked against the checkpoint's. Without it the observation size is checked on
            the first :meth:`act`.

    Raises:
        MissingCheckpoint: no file at ``checkpoint``; the message says how to train one.
        rl.CheckpointError: the file is not a readable DDPG checkpoint, is damaged (checksum),
            or its sizes differ from the env's (the message names the file and both shapes).
    """

    name = "ddpg"

    def __init__(self, physics: Physics, checkpoint: str = DEFAULT_CHECKPOINT,
                 action_repeat: int | None = None, env=None) -> None:
        super().__init__(physics)
        path = Path(checkpoint)
        if not path.is_file() and not path.is_absolute() and (ROOT / path).is_file():
            path = ROOT / path
        if not path.is_file():
            raise MissingCheckpoint(
                f"ddpg controller: no policy checkpoint at {path}; train one with "
                f"`{TRAIN_COMMAND}` or give another file with controller.checkpoint=<file.pt>"
            )
        from rl.checkpoint import check_env_dims
        from rl.ddpg import DDPG

        self.checkpoint = path
        payload = DDPG.read_checkpoint(path)  # checksum verified
        if env is not None:
            with_map = bool(getattr(env.unwrapped, "include_map", False))
            check_env_dims(path, payload["config"], env,
                           map_free_obs=MAP_FREE_OBS if with_map else None)
        self.agent = DDPG.from_checkpoint(path, rng=np.random.default_rng(0))
        if action_repeat is None:
            action_repeat = payload["extra"].get("action_repeat") or 1
        if isinstance(action_repeat, bool) or not isinstance(action_repeat, int | float) or \
                int(action_repeat) != action_repeat or action_repeat < 1:
            raise ValueError(f"ddpg controller: action_repeat must be a positive integer, got "
                             f"{action_repeat!r}")
        self.action_repeat = int(action_repeat)
        self._held: np.ndarray | None = None
        self._held_goal: np.ndarray | None = None
        self._age = 0

    def reset(self, obs: dict) -> None:
        super().reset(obs)
        self._held, self._held_goal, self._age = None, None, 0

    def act(self, obs: dict, target_xy) -> np.ndarray:
        goal = self.target(target_xy).astype(np.float32)
        fresh = (self._held is None or self._age >= self.action_repeat
                 or not np.array_equal(goal, self._held_goal))
        if fresh:
            vec = np.asarray(obs["observation"], dtype=np.float32)
            if vec.shape[0] != self.agent.obs_dim:
                if self.agent.obs_dim != MAP_FREE_OBS or vec.shape[0] < MAP_FREE_OBS:
                    from rl.replay import CheckpointError

                    raise CheckpointError(
                        f"checkpoint {self.checkpoint}: observation shape "
                        f"({self.agent.obs_dim},) does not match the env's {vec.shape}")
                vec = vec[:MAP_FREE_OBS]  # a policy trained without the map
            action = self.agent.act(vec, goal, deterministic=True)
            self._held = np.clip(action, -1.0, 1.0).astype(np.float32)
            self._held_goal, self._age = goal, 0
        self._age += 1
        return self._held.copy()
