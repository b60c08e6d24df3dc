# PID on the position error, its output (a desired acceleration) looked up in the learnt
# clusters (reference, section 4.2.3; its gains 0.5 / 0.01 / 0.001 were the starting point).
name: pid
kp: 25.0           # (m/s^2) per m
ki: 2.0            # (m/s^2) per (m s)
kd: 9.0            # (m/s^2) per (m/s)
i_limit: 0.01      # m s, anti-windup bound of the integral
max_acc: 0.5
clip_deg: 8.0
n_clusters: 100
k: 4
n_commands: 1500
seed: 0
