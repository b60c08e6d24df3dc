# Ball preset: 18 mm air-filled shell of 0.3 g with air drag: needs large tilts.
defaults:
  - perturb: none     # configs/sim/perturb/: none (nominal), randomised (domain randomisation)
  - _self_

ball: balloon
actuator: pid        # pid: the board's internal PID tracks the command; direct: joint servo
max_tilt_deg: 10.0   # tilt of a full-scale action, degrees (mechanical limit 10)
board: {}            # extra maze.board.Board arguments (pid_gains, substeps, max_speed, ...)
