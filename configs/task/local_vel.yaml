# The low-level skill with velocity goals, for any board: hops of 1.5-10 cm in line of sight to
# a goal that is a position and a velocity (at rest, or passed at speed like a plan's waypoint),
# over 2 cm grids, lattice mazes drawn at 2-15 mm cells with corridors of 1.2-4 ball diameters,
# and metric boards with round holes. Success: within 1 cm, and the velocity within 2.5 cm/s
# (+ 25 % of the goal's speed). No layout here belongs to the generalisation suite (maze.suite
# uses seed 0 for grids and 1-6 for boards; these use 1000 and up): it is the evaluation set.
name: local_vel
env_id: LabyrinthLocal-v0
layouts: [classic, open, rooms]  # built-in layouts (maze.Maze.names())
generated:               # seeded 2 cm grids
  - {kind: backtracker, size: 13, seed: 1000, count: 1}
  - {kind: braid, size: 15, seed: 1000, count: 1}
  - {kind: rooms, size: 15, seed: 1000, count: 1}
lattices:                # one carved lattice drawn at several cell sizes and corridor widths
  - {kind: backtracker, n: 4, seed: 1000, count: 1, cells_mm: [3, 8], corridors_d: [1.25, 2.5]}
  - {kind: braid, n: 4, seed: 1001, count: 1, cells_mm: [2, 15], corridors_d: [1.6, 4.0]}
  - {kind: rooms, n: 6, seed: 1002, count: 1, cells_mm: [4], corridors_d: [1.35, 3.2]}
boards:                  # generated metric boards: 4-5 mm strips and 7-7.5 mm holes
  - {seed: 1000, count: 3, size: [0.24, 0.21]}
weights: null            # relative frequency per layout (null: uniform)
curriculum: null         # stages of the training mix, easy to hard (see track_curriculum.yaml)
env:                     # maze.env.LabyrinthLocalEnv keyword arguments
  goal_velocity: true    # goals (x, y, vx, vy): position and velocity
  velocity_tolerance: 0.025      # m/s at a stop
  velocity_rel_tolerance: 0.25   # share of the goal's speed added at speed
  moving_goal_share: 0.5 # hops whose goal is passed at speed (the others end at rest)
  goal_speed: [0.03, 0.2]        # m/s, capped by sqrt(2 * goal_accel * hop length)
  goal_accel: 0.3        # m/s^2
  goal_turn_deg: 45      # a moving goal's velocity: the hop's direction turned by up to this
  min_goal_dist: 0.015   # m
  max_goal_dist: 0.10    # m
  goal_tolerance: 0.01   # m
  axis_share: 0.3        # hops along the axes (found in corridors barely wider than the ball)
max_episode_steps: 150   # env steps of 10 ms: 1.5 s per hop
action_repeat: 5         # env steps each action is held
chain_hops: 3            # training episodes chain this many hops, the last one at rest
n_envs: 8                # envs stepped together (Gymnasium's vector API), one actor call a step
vector: sync             # sync (one process) or async (a worker process per env)
budget:                  # rl.TrainConfig schedule: epochs x cycles x episodes (2000 episodes)
  n_epochs: 25
  n_cycles: 10
  n_episodes_per_cycle: 8
  n_batches: 120         # gradient steps per cycle (about 0.6 per agent step)
  n_eval_episodes: 100   # deterministic evaluation episodes per epoch (single hops)
