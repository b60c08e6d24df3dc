# @package _global_
# Demonstration ablation: behaviour cloning on every demonstrated action (no Q-filter).
variant: rays_bc
rl:
  agent:
    q_filter: false
