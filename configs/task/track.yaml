# The low level where the danger is, seeing it: velocity-goal hops (as local_vel) on real-size
# boards with 35-50 holes beside a winding course and on lattice mazes with corridors of
# 1.3-4 ball diameters, the policy reading rays to the walls and to the holes' edges around the
# ball (maze.observation.Sensing), starting from demonstrations of the cmpc low level (Nair et al.
# 2018: a demonstration buffer, a behaviour-cloning loss with a Q-filter; rl=ddpg_demo). A fall
# is terminal and costly (rl.replay.fail_reward). No layout here belongs to the generalisation
# suite (it uses seed 0 for grids and 1-6 for boards; these use 2000 and up).
name: track
env_id: LabyrinthLocal-v0
layouts: [open]          # one open board: hops at any angle and speed
generated: []
lattices:                # corridors of 1.3-4 ball diameters at 3-8 mm cells
  - {kind: backtracker, n: 5, seed: 2000, count: 1, cells_mm: [3, 8], corridors_d: [1.3, 2.5]}
  - {kind: braid, n: 5, seed: 2001, count: 1, cells_mm: [4], corridors_d: [1.6, 4.0]}
boards:                  # real-size generated boards: holes beside the turns of the course
  - {seed: 2000, count: 5, size: [0.276, 0.231], holes: [35, 50]}
weights: null
curriculum: null         # stages of the training mix, easy to hard (see track_curriculum.yaml)
env:                     # maze.env.LabyrinthLocalEnv keyword arguments (as local_vel, plus sensing)
  goal_velocity: true
  velocity_tolerance: 0.025
  velocity_rel_tolerance: 0.25
  moving_goal_share: 0.5
  goal_speed: [0.03, 0.2]
  goal_accel: 0.3
  goal_turn_deg: 45
  min_goal_dist: 0.015
  max_goal_dist: 0.10
  goal_tolerance: 0.01
  axis_share: 0.3
  sensing:               # maze.observation.Sensing: what the policy sees of the board
    rays: 16             # directions; each gives the free distance to a wall and to a hole
    ray_range: 0.05      # m: distances capped here
    patch: 0             # cells a side of an egocentric wall/hole patch (0: none)
    patch_cell: 0.004    # m
max_episode_steps: 150
action_repeat: 5
chain_hops: 3
n_envs: 8
vector: sync
demos:                   # experiments.training.task_demos: the teacher's episodes (null: none)
  file: null             # a .npz; null: collected into the run folder
  episodes: 160          # kept episodes (each up to 3 chained hops)
  teacher: cmpc          # a controller name: the low level that demonstrates
  teacher_params: {}
  successes_only: false  # keep every episode (the Q-filter sorts the good from the bad)
  seed: 10000
residual: null           # {base: cmpc, scale: 0.5}: learn a correction over a base low level
budget:
  n_epochs: 12
  n_cycles: 10
  n_episodes_per_cycle: 8
  n_batches: 120
  n_eval_episodes: 50
