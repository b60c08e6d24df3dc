# @package _global_
# Ablations of the velocity-goal skill: HER next / future / none x action repeat 1 / 5 x chained
# hops on / off x 3 seeds (36 runs, 2 at a time), each on a fixed budget of 80 training
# episodes (10 cycles of 8), scored by its evaluation after them (50 single hops):
#   python -m experiments.train -m +sweep=ablations
#   python -m experiments.report_training --ablations multirun/ablations/<time> --readme README.md
# With action repeat 1 an agent step is 10 ms: gamma (per agent step) and the per-hop limit in env
# steps stay as they are, so the ablation changes the repeat alone.
defaults:
  - override /task: local_vel
  - override /rl: ddpg_vel
  - override /hydra/launcher: local

progress: false
final_eval_episodes: 0   # the score is the last epoch's evaluation
task:
  budget:
    n_epochs: 1          # 1 x 10 cycles x 8 episodes = 80 episodes (the sweep fits in about
    n_eval_episodes: 50  # an hour on 2 shared cores)
rl:
  replay:
    capacity: 100        # episodes: the whole budget

hydra:
  sweep:
    dir: multirun/ablations/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      rl.replay.strategy: next,future,none
      task.action_repeat: 1,5
      task.chain_hops: 1,3
      seed: 0,1,2
