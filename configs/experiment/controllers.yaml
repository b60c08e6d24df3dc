# @package _global_
# Every controller behind one planner (convex), on the built-in layouts, three seeds:
#   python -m experiments.run -m experiment=controllers
# ddpg uses the shipped checkpoints/ddpg_local_vel.pt (python -m experiments.train task=local_vel).
defaults:
  - /planner: convex
  - override /hydra/launcher: local

episodes: 8
random_start_goal: true
progress: false

hydra:
  sweep:
    dir: multirun/controllers/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweeper:
    params:
      controller: direction,knn,pid,mpc,cmpc,ddpg
      maze: classic,rooms,spiral,holes,large
      seed: 0,1,2
