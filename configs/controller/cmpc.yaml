# Constrained MPC (DAQP): tracks the plan follower's moving reference (position and velocity
# along the plan's speed profile) under the tilt and tilt-rate limits, keeping the ball off the
# walls and out of the holes near its predicted path. Needs the `mpc` extra (daqp).
name: cmpc
horizon: 30          # prediction steps of 10 ms
q_pos: 1.0           # 1/m^2
q_vel: 0.05          # s^2/m^2
r: 0.002             # 1/rad^2
r_rate: 0.05         # 1/rad^2 per step of command change
wall_margin: 0.0002  # m beyond the ball radius from walls
hole_margin: 0.001   # m outside holes
n_obstacles: 3       # nearest walls/holes constrained per predicted step
max_speed: 0.4       # m/s: cruise speed towards a plain target (no reference)
iter_limit: 2000     # solver iterations per step (a count, not a time: same seed, same result)
n_commands: 1500
seed: 0
