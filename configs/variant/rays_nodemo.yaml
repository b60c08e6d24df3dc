# @package _global_
# Demonstration ablation: no demonstrations (plain DDPG + HER with rays and a costly fall).
variant: rays_nodemo
task:
  demos:
    episodes: 0
rl:
  agent:
    bc_weight: 0.0
