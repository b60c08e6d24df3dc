"""Train Stable-Baselines3 TD3 + HER on the low-level skill, LabyrinthLocal-v0.

    python examples/train_sb3_her.py --steps 50000 --out td3_her_local.zip

Needs SB3: pip install -e .[bench]
"""
import argparse

import gymnasium as gym
from stable_baselines3 import TD3, HerReplayBuffer

import maze  # noqa: F401  (registers the env ids)

parser = argparse.ArgumentParser()
parser.add_argument("--steps", type=int, default=50_000, help="agent steps of training")
parser.add_argument("--out", default="td3_her_local.zip", help="where the model goes")
args = parser.parse_args()

env = gym.make("LabyrinthLocal-v0", maze="classic")
model = TD3("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
            replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
            learning_starts=min(1000, args.steps // 2), seed=0, verbose=0)
model.learn(total_timesteps=args.steps)
model.save(args.out)
print(f"trained {model.num_timesteps} steps; saved {args.out}")
