# Domain randomisation: every perturbation drawn per episode over the benchmark's levels
# (python -m experiments.bench sim2real), from the env's seeded generator. Pick it with
# sim/perturb=randomised; any key can still be set, e.g. sim.perturb.obs_noise_m=0.
defaults:
  - none
  - _self_

tilt_offset_deg: [[-0.5, -0.5], [0.5, 0.5]]
actuator_delay_s: [0.0, 0.04]
backlash_deg: [0.0, 0.2]
tilt_rate_scale: [0.5, 1.0]
plate_warp_mm: [0.0, 0.3]
warp_seed: [0, 1000]
friction_scale: [0.5, 4.0]
restitution_scale: [0.5, 2.0]
ball_radius_scale: [0.98, 1.02]
ball_mass_scale: [0.8, 1.25]
obs_delay_steps: [0, 2]
obs_noise_m: [0.0, 0.0002]
