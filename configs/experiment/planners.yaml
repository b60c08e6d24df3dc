# @package _global_
# Every planner behind one controller (mpc), on the built-in layouts, three seeds:
#   python -m experiments.run -m experiment=planners
# Start and goal are drawn per episode (same draws for every planner at one seed).
defaults:
  - override /controller: mpc
  - override /hydra/launcher: local

episodes: 8
random_start_goal: true
progress: false

hydra:
  sweep:
    dir: multirun/planners/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweeper:
    params:
      +planner: astar,attraction,convex,curiosity,floodfill,los,prm,quadtree,rrt
      maze: classic,rooms,spiral,holes,large
      seed: 0,1,2
