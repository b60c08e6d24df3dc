# @package _global_
# Ablations of the learned low level on task=track (3 seeds each): observation none / rays /
# patch (with BC + Q-filter demonstrations), demonstrations none / BC / BC + Q-filter (with rays),
# and a residual over cmpc, each on a fixed budget of 80 training episodes (1 epoch of 10
# cycles of 8), scored by its last evaluation (50 single hops of the task):
#   python -m experiments.train -m +sweep=learned
#   python -m experiments.bench_rl --ablations multirun/learned/<time>
defaults:
  - override /task: track
  - override /rl: ddpg_demo
  - override /hydra/launcher: local

progress: false
final_eval_episodes: 0   # the score is the last epoch's evaluation
task:
  budget:
    n_epochs: 1
    n_eval_episodes: 50
rl:
  replay:
    capacity: 300

hydra:
  launcher:
    n_jobs: 3
  sweep:
    dir: multirun/learned/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      seed: 0,1,2
      +variant: rays_bcq,none_bcq,patch_bcq,rays_nodemo,rays_bc,rays_residual
