# Build one planner's waypoint graph of one layout, evaluate it, draw it:
#   python -m experiments.plan +planner=convex maze=classic
defaults:
  - maze: classic   # maze=<built-in name>, or maze=file maze.path=<layout file>
  - _self_
  # no planner here on purpose: `+planner=<name>` adds one (configs/planner/<name>.yaml)

seed: 0        # seeds the planner and the evaluation pairs
n_pairs: 200   # random start/goal pairs of the evaluation
clearance: null        # metres the ball centre keeps from walls and the frame; null: ball radius + 1 mm
hole_clearance: null   # metres it keeps outside every hole's edge; null: 1 mm
