# Any importable policy as the low level: an object with reset(obs) and act(obs, target_xy)
# that returns a tilt action in [-1, 1]^2 (obs: the env's dict observation; target_xy: metres).
#   python -m experiments.run controller=external controller._target_=my_pkg.MyPolicy +planner=convex
# Other keys go to its constructor: +controller.gain=2.0; a constructor with an `env` argument
# also gets the env. Our own DDPG files: controller=ddpg controller.checkpoint=<file.pt>.
name: external
_target_: ???
