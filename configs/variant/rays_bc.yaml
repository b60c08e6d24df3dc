# @package _global_
# Demonstration ablation: behaviour cloning on every demonstrated action (no Q-filter).
variant: rays_bc
rl:
  agent:
    q_filter: false
task:
  demos:
    episodes: 80   # the demonstrations budget (here: the sweep file would win over a variant)
    file: outputs/demos/track_rays_80.npz
