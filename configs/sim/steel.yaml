# Ball preset: 1/2 inch chrome steel ball (12.7 mm, 8.4 g): the classic labyrinth ball.
defaults:
  - perturb: none     # configs/sim/perturb/: none (nominal), randomised (domain randomisation)
  - _self_

ball: steel
actuator: pid        # pid: the board's internal PID tracks the command; direct: joint servo
max_tilt_deg: 5.0    # tilt of a full-scale action, degrees (mechanical limit 10)
board: {}            # extra maze.board.Board arguments (pid_gains, substeps, max_speed, ...)
