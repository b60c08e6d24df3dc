"""A learnt low-level controller: our DDPG policy (reference, section 4.2.4).

The policy is goal-conditioned (a universal value function approximator): it reads the env's
observation vector and a goal, here the current waypoint. It is trained on the local task
(``LabyrinthLocal-v0``: short hops in line of sight) by ``python -m experiments.train task=local``,
which writes ``checkpoints/ddpg_local.pt``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers.base import Controller, Physics

DEFAULT_CHECKPOINT = "checkpoints/ddpg_local.pt"
TRAIN_COMMAND = "python -m experiments.train task=local"


class MissingCheckpoint(FileNotFoundError):
    """No policy checkpoint where the ddpg controller looks for one."""


class DdpgController(Controller):
    """Act with a trained DDPG actor (deterministic, no exploration noise).

    Args:
        physics: the board's physics (only ``max_tilt`` and ``dt`` matter: the policy acts in
            action units directly).
        checkpoint: path of a ``rl.DDPG`` checkpoint (``.pt``).

    Raises:
        MissingCheckpoint: no file at ``checkpoint``; the message says how to train one.
        rl.CheckpointError: the file is not a readable DDPG checkpoint.
    """

    name = "ddpg"

    def __init__(self, physics: Physics, checkpoint: str = DEFAULT_CHECKPOINT) -> None:
        super().__init__(physics)
        path = Path(checkpoint)
        if not path.is_file():
            raise MissingCheckpoint(
                f"ddpg controller: no policy checkpoint at {path}; train one with "
                f"`{TRAIN_COMMAND}` (it writes {DEFAULT_CHECKPOINT}) or pass checkpoint=<file>"
            )
        from rl.ddpg import DDPG

        self.checkpoint = path
        self.agent = DDPG.from_checkpoint(path, rng=np.random.default_rng(0))

    def act(self, obs: dict, target_xy) -> np.ndarray:
        vec = np.asarray(obs["observation"], dtype=np.float32)
        if vec.shape[0] > self.agent.obs_dim:
            vec = vec[: self.agent.obs_dim]  # a policy trained without the map
        goal = self.target(target_xy).astype(np.float32)
        action = self.agent.act(vec, goal, deterministic=True)
        return np.clip(action, -1.0, 1.0).astype(np.float32)
