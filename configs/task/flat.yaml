# The flat baseline (reference, section 5.1): one policy from the layout's start to its goal on a
# whole maze, no planner. The reference saw no progress with a budget that solved the local task.
name: flat
env_id: Labyrinth-v0
layouts: [classic]
generated: []
weights: null
curriculum: null         # stages of the training mix, easy to hard (see track_curriculum.yaml)
env:                     # maze.env.LabyrinthEnv keyword arguments
  goal_tolerance: 0.01   # m
max_episode_steps: 500   # env steps: 5 s of simulated time, the reference's step limit
action_repeat: 5         # as task=local
budget:                  # the same schedule as task=local
  n_epochs: 40
  n_cycles: 25
  n_episodes_per_cycle: 2
  n_batches: 40
  n_eval_episodes: 10
