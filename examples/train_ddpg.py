"""Train our DDPG + HER on the low-level skill, LabyrinthLocal-v0, and score it behind a plan.

    python examples/train_ddpg.py --epochs 20 --out runs/ddpg_local

The same as ``python -m experiments.train task=local`` does with its configs, in plain Python.
"""
import argparse

import gymnasium as gym

import experiments
import maze  # noqa: F401  (registers the env ids)
from rl import TrainConfig, make_agent_and_buffer, train

parser = argparse.ArgumentParser()
parser.add_argument("--epochs", type=int, default=20)
parser.add_argument("--cycles", type=int, default=10, help="cycles per epoch")
parser.add_argument("--out", default="runs/ddpg_local", help="checkpoints and TensorBoard")
parser.add_argument("--seeds", type=int, default=5, help="seeds of the evaluation")
args = parser.parse_args()

env = gym.make("LabyrinthLocal-v0", maze="classic").unwrapped
eval_env = gym.make("LabyrinthLocal-v0", maze="classic").unwrapped
agent, buffer = make_agent_and_buffer(env, seed=0, capacity=2000)
config = TrainConfig(n_epochs=args.epochs, n_cycles=args.cycles, n_eval_episodes=10,
                     progress=False)
result = train(env, agent, buffer, config, eval_env=eval_env, log_dir=f"{args.out}/tb",
               checkpoint_dir=f"{args.out}/checkpoints")
print(f"trained {result.total_episodes} episodes; best hop success {result.best_success:.0%}")

# The trained policy as the low level behind the convex planner, on a whole layout:
setup = experiments.Setup(controller="ddpg", planner="convex",
                          controller_params={"checkpoint": str(result.best_checkpoint)})
score = experiments.evaluate(setup, layouts=["classic"], seeds=range(args.seeds))
print(f"behind convex on classic: success {score.summary['success_rate']:.0%}")
