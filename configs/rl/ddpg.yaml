# DDPG with hindsight experience replay: rl.DDPG, rl.HerReplayBuffer and the update schedule.
agent:                   # rl.DDPG keyword arguments
  hidden_sizes: [256, 256]   # actor and critic hidden layers (about 1 MB of weights)
  actor_lr: 0.001
  critic_lr: 0.001
  gamma: 0.95            # discount per agent step (task.action_repeat env steps: 50 ms)
  tau: 0.05              # Polyak rate of the target networks (per schedule.target_update)
  noise_std: 0.2         # Gaussian exploration noise, action units
  random_eps: 0.3        # share of uniformly random exploration actions
  action_l2: 0.05        # actor penalty on squared actions (1.0 keeps a point mass from moving)
  clip_target: true      # clip critic targets to the sparse reward's return range
  norm_eps: 0.01         # std floor of the observation / goal normalisers
  norm_clip: 5.0         # bound of normalised inputs
  features: raw          # network inputs: raw (the env's own) or relative (velocities, goal - ball)
replay:                  # rl.HerReplayBuffer keyword arguments
  capacity: 4000         # episodes kept (the whole budget of a task)
  strategy: future       # HER goals: future, final, next (the reference's) or none
  k: 4                   # relabelled goals per real one (relabel share k / (k + 1))
schedule:                # rl.TrainConfig update settings
  batch_size: 256        # transitions per gradient step
  target_update: batch   # move the target networks after every gradient step (or: cycle)
