"""Learning: our DDPG with hindsight experience replay, its training loop and checkpoints.

Importing the package registers the sanity task ``PointMassGoal-v0`` (:mod:`rl.pointmass`).
"""

import gymnasium as gym

from rl.checkpoint import check_env_dims, content_digest
from rl.collect import VectorCollector, make_vector_env
from rl.curriculum import Curriculum, Stage
from rl.ddpg import DDPG, CheckpointError, polyak_update
from rl.export import export_policy
from rl.normalizer import Normalizer
from rl.pointmass import PointMassGoalEnv
from rl.replay import Batch, HerReplayBuffer
from rl.train import TrainConfig, TrainResult, final_evaluation, make_agent_and_buffer, train

if "PointMassGoal-v0" not in gym.registry:
    gym.register(id="PointMassGoal-v0", entry_point="rl.pointmass:PointMassGoalEnv")

__all__ = [
    "DDPG",
    "Batch",
    "CheckpointError",
    "Curriculum",
    "HerReplayBuffer",
    "Normalizer",
    "PointMassGoalEnv",
    "Stage",
    "TrainConfig",
    "TrainResult",
    "VectorCollector",
    "check_env_dims",
    "content_digest",
    "export_policy",
    "final_evaluation",
    "make_agent_and_buffer",
    "make_vector_env",
    "polyak_update",
    "train",
]
