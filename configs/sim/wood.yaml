# Ball preset: 18 mm wooden bead: rougher, rolling friction.
defaults:
  - perturb: none     # configs/sim/perturb/: none (nominal), randomised (domain randomisation)
  - _self_

ball: wood
actuator: pid        # pid: the board's internal PID tracks the command; direct: joint servo
max_tilt_deg: 5.0    # tilt of a full-scale action, degrees (mechanical limit 10)
board: {}            # extra maze.board.Board arguments (pid_gains, substeps, max_speed, ...)
