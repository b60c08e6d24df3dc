# The nominal physics. Every perturbation (maze/perturb.py) is listed so that any can be set from
# the command line, e.g. sim.perturb.actuator_delay_s=0.04 or sim.perturb.tilt_offset_deg=[0.5,0];
# a value, or a range [low, high] drawn per episode from the env's seeded generator (domain
# randomisation). null: nominal.
tilt_offset_deg: null    # deg (x, y): a mis-levelled base; a range is [[x_lo, y_lo], [x_hi, y_hi]]
actuator_delay_s: null   # s: extra dead time of the tilt command
backlash_deg: null       # deg: the actuator's dead band on a reversal (play)
tilt_rate_scale: null    # 1: factor on the actuator's rate limits (below 1: slower motors)
plate_warp_mm: null      # mm: peak height of the warped plate's hills (real collision shapes)
warp_seed: null          # integer: the hills' layout
friction_scale: null     # 1: factor on the ball's lateral, rolling and spinning friction
restitution_scale: null  # 1: factor on the ball's restitution (wall bounce), capped at 1
ball_radius_scale: null  # 1: factor on the ball's radius
ball_mass_scale: null    # 1: factor on the ball's mass
obs_delay_steps: null    # control steps: age of what the controller sees
obs_noise_m: null        # m: noise (std per axis) of each observed ball position
