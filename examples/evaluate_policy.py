"""Score any policy on a family of layouts, with confidence intervals across seeds.

    python examples/evaluate_policy.py --family boards --seeds 5

A policy is anything with ``act(obs)`` (here a hand-written one), an SB3 model, a low level
with ``act(obs, target_xy)`` behind a planner, or a controller by name.
"""
import argparse

import numpy as np

import experiments


class TowardsGoal:
    """Tilt the board straight towards the goal (no plan): a baseline a policy should beat."""

    def act(self, obs):
        d = obs["desired_goal"][:2] - obs["achieved_goal"][:2]
        return np.clip(d / 0.02, -1.0, 1.0)


parser = argparse.ArgumentParser()
parser.add_argument("--family", default="boards", help="boards, cells, mazes or rooms")
parser.add_argument("--seeds", type=int, default=5)
parser.add_argument("--quick", action="store_true", help="the family's quick subset")
parser.add_argument("--max-steps", type=int, default=None,
                    help="episode limit, steps of 10 ms (default: fitted to each layout)")
args = parser.parse_args()

seeds = range(args.seeds)
env = {"max_episode_steps": args.max_steps} if args.max_steps else {}
mine = experiments.evaluate(TowardsGoal(), family=args.family, seeds=seeds, quick=args.quick,
                            planner=None, env=env)
pid = experiments.evaluate("pid", family=args.family, seeds=seeds, quick=args.quick, env=env)
for name, res in (("towards the goal", mine), ("pid + convex", pid)):
    print(f"{name:<17} success IQM {res.interval('success').format(percent=True)}, "
          f"falls {res.summary['falls']}, episodes {res.summary['episodes']}")
better = experiments.probability_of_improvement(pid.scores("success"), mine.scores("success"))
print(f"P(pid + convex beats towards the goal) = {better.format()}")
