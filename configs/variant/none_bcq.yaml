# @package _global_
# Observation ablation: no local geometry (the ball, its tilts and the goal only).
variant: none_bcq
task:
  env:
    sensing: {rays: 0, patch: 0}
  demos:
    file: outputs/demos/track_none_80.npz
