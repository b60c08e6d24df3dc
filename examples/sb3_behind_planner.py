"""A trained SB3 policy as the low level behind a planner (PlanFollower) on a whole layout.

    python examples/sb3_behind_planner.py --model td3_her_local.zip --maze classic

The model is one trained on LabyrinthLocal-v0 (examples/train_sb3_her.py): it reaches a nearby
goal; the plan follower hands it the plan's waypoints one after the other.
"""
import argparse

import gymnasium as gym
from stable_baselines3 import TD3

import maze  # noqa: F401  (registers the env ids)
from controllers import PlanFollower
from experiments.evaluation import run_episode
from rl.sb3 import SB3LowLevel

parser = argparse.ArgumentParser()
parser.add_argument("--model", default="td3_her_local.zip")
parser.add_argument("--maze", default="classic")
parser.add_argument("--steps", type=int, default=3000, help="episode limit, steps of 10 ms")
args = parser.parse_args()

# (SB3 loads a model with a HER buffer only together with an env of the kind it trained on)
model = TD3.load(args.model, env=gym.make("LabyrinthLocal-v0", maze=args.maze))
env = gym.make("Labyrinth-v0", maze=args.maze, max_episode_steps=args.steps)
follower = PlanFollower(maze=env.unwrapped.maze, planner="convex", low=SB3LowLevel(model),
                        env=env)
episode = run_episode(env, follower, seed=0)
rec = episode.record
print(f"{args.maze}: success {rec['success']} ({rec['reason'] or 'at the goal'}), "
      f"{rec['waypoints']} waypoints, {rec['steps']} steps, {rec['wall_hits']} wall hits")
env.close()
