# @package _global_
# One agent (convex planner + mpc, its model learnt per ball) on every ball preset:
#   python -m experiments.run -m experiment=ball_presets
defaults:
  - /planner: convex
  - override /controller: mpc
  - override /hydra/launcher: local

episodes: 8
random_start_goal: true
progress: false

hydra:
  sweep:
    dir: multirun/ball_presets/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweeper:
    params:
      sim: steel,glass,wood,balloon
      maze: classic,rooms,spiral
      seed: 0,1,2
