# The low-level skill: short hops (2-8 cm) in line of sight, from rest, on the kinds of layout a
# plan follower meets. Each episode picks one layout; the ball must come within 1 cm of the goal.
name: local
env_id: LabyrinthLocal-v0
layouts: [classic, open, rooms]   # built-in layouts (maze.Maze.names())
generated:               # seeded procedural layouts (seeds apart from the benchmark's 0-19)
  - {kind: backtracker, size: 13, seed: 1000, count: 2}
  - {kind: braid, size: 15, seed: 1000, count: 2}
  - {kind: rooms, size: 15, seed: 1000, count: 2}
weights: null            # relative frequency per layout (null: uniform)
curriculum: null         # stages of the training mix, easy to hard (see track_curriculum.yaml)
env:                     # maze.env.LabyrinthLocalEnv keyword arguments
  min_goal_dist: 0.02    # m
  max_goal_dist: 0.08    # m
  goal_tolerance: 0.01   # m
max_episode_steps: 100   # env steps of 10 ms: 1 s of simulated time per hop
action_repeat: 5         # env steps each action is held (a tilt held 10 ms barely moves the ball)
chain_hops: 3            # training episodes chain this many hops: later ones start with the ball
                         # moving, as when a plan follower switches waypoint (evaluation: 1 hop)
budget:                  # rl.TrainConfig schedule: epochs x cycles x episodes (2000 episodes)
  n_epochs: 40
  n_cycles: 25
  n_episodes_per_cycle: 2
  n_batches: 40          # gradient steps per cycle
  n_eval_episodes: 50    # deterministic evaluation episodes per epoch
