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

hydra:
  run:
    dir: outputs/plan/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweep:
    dir: multirun/plan/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  callbacks:
    record_failure:      # a run that raises leaves error.txt for experiments.report
      _target_: experiments.callbacks.RecordFailure
    check_launcher:      # a sweep on a launcher whose plugin is missing: the pip command
      _target_: experiments.callbacks.CheckLauncher
    sweep_progress:      # "job 17 of 135" as sweep jobs start and end
      _target_: experiments.callbacks.SweepProgress
  job:
    chdir: false
