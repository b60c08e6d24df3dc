# @package _global_
# The flat baseline (the controller drives straight at the goal) against the same controller
# behind the convex planner (reference, chapter 5):
#   python -m experiments.run -m experiment=flat_vs_hierarchical
# `agent` picks the planner config below; `flat` leaves `planner` null, as a run without
# `+planner` has it.
defaults:
  - /planner@planner_of.two_level: convex
  - override /hydra/launcher: local

agent: two_level          # flat | two_level
planner_of:               # the planner of each agent
  flat: null
planner: ${planner_of.${agent}}

episodes: 8
random_start_goal: true
progress: false

hydra:
  sweep:
    dir: multirun/flat_vs_hierarchical/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweeper:
    params:
      agent: flat,two_level
      controller: pid,mpc
      maze: classic,rooms,spiral,holes,large
      seed: 0,1,2
