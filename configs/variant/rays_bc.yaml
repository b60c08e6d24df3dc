# @package _global_
# Demonstration ablation: behaviour cloning on every demonstrated action (no Q-filter).
variant: rays_bc
rl:
  agent:
    q_filter: false
task:
  demos:
    file: outputs/demos/track_rays_80.npz
