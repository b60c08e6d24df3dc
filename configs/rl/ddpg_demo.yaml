# DDPG + HER with demonstrations (Nair et al. 2018) for task=track: relative input features, a
# behaviour-cloning loss on the demonstrated actions with a Q-filter, and a costly fall.
defaults:
  - ddpg
  - _self_

agent:
  features: relative
  bc_weight: 10.0        # weight of the behaviour-cloning loss (0: demonstrations only replayed)
  q_filter: true         # clone only where the critic rates the teacher's action above the policy's
replay:
  fail_reward: -20.0     # a fall's last step: -1 / (1 - gamma), the value of never arriving
schedule:
  demo_batch_size: 64    # demonstration transitions beside each replay minibatch of 256
