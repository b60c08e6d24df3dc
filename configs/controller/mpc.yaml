# LQR on a linear ball + actuator model identified by least squares from the random-command
# samples: plans its deceleration, arrives slowly (the low-velocity arrival of reference, 5.3).
name: mpc
q_pos: 1.0         # 1/m^2
q_vel: 0.04        # s^2/m^2
q_tilt: 0.0        # 1/rad^2
r: 0.05           # 1/rad^2
max_speed: 0.35    # m/s cruise speed on long hops
n_commands: 1500
seed: 0
