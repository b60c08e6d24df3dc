# @package _global_
# Residual over cmpc (Johannink et al. 2019): the policy adds up to 0.5 of full tilt to cmpc's
# action; no demonstrations (the base already acts as the teacher would).
variant: rays_residual
task:
  residual: {base: cmpc, scale: 0.5, params: {}}
  demos:
    episodes: 0
rl:
  agent:
    bc_weight: 0.0
