# The main run: a low-level controller, optionally behind a planner, on one layout.
#   python -m experiments.run                      # mpc straight at the goal (the flat baseline)
#   python -m experiments.run +planner=convex      # the two-level agent
#   python -m experiments.run maze=spiral controller=pid sim=glass +planner=convex episodes=5
#   python -m experiments.run maze=file maze.path=my_layout.txt +planner=convex video=true
defaults:
  - maze: classic        # configs/maze/: a built-in layout, or `file` with maze.path=<file>
  - controller: cmpc     # configs/controller/: direction, knn, pid, mpc, cmpc, ddpg, external
  - sim: steel           # configs/sim/: ball preset and actuator (steel, glass, wood, balloon)
  # planner: absent on purpose; `+planner=<name>` adds one (configs/planner/)
  - _self_
  - experiment: null     # configs/experiment/: a sweep's deltas, e.g. `-m experiment=planners`

episodes: 3              # episodes run
seed: 0                  # seeds env resets, planner and controller sampling
max_steps: 3000          # episode limit, steps of 10 ms (30 s of simulated time)
goal_tolerance: 0.01     # m: success radius around the goal
random_start_goal: false # true: draw start and goal per episode even where the layout fixes them
start_jitter: 0.002      # m: the ball lands up to this far from the start cell's centre (per axis)
video: false             # true: write episode.mp4 of the first episode
video_size: 256          # px, square frames
progress: true           # tqdm progress bar over episodes
follow:                  # controllers.PlanFollower parameters
  radius: 0.008          # m: an intermediate waypoint is reached within this distance
  early_speed: 0.08      # m/s: switch early to a visible next waypoint below this speed
  shortcut: false        # let the graph drop waypoints in line of sight of each other
  lost_steps: 30         # replan after the waypoint is out of sight this long (steps)
  stall_steps: 200       # replan after this many steps without progress
  max_hits: 3            # replan after this many wall hits within hit_window steps
  hit_window: 100

hydra:
  run:                   # <maze>-<planner|flat>-<controller>-s<seed>/<time>-<pid>: never shared
    dir: outputs/run/${lab.run_name:}/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweep:                 # one folder per sweep, a numbered folder per job, named by what ran
    dir: multirun/run/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
    subdir: ${hydra.job.num}-${lab.run_name:}
  callbacks:
    record_failure:      # a run that raises leaves error.txt for experiments.report
      _target_: experiments.callbacks.RecordFailure
    check_launcher:      # a sweep on a launcher whose plugin is missing: the pip command
      _target_: experiments.callbacks.CheckLauncher
    sweep_progress:      # "job 17 of 135" as sweep jobs start and end
      _target_: experiments.callbacks.SweepProgress
  job:
    chdir: false
