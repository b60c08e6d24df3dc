# DDPG + HER for the velocity-goal task (task=local_vel): relative input features (the ball's
# velocities from its position history, the goal relative to the ball). Otherwise as ddpg.yaml.
defaults:
  - ddpg
  - _self_

agent:
  features: relative
