# @package _global_
# Observation ablation: no local geometry (the ball, its tilts and the goal only).
variant: none_bcq
task:
  env:
    sensing: {rays: 0, patch: 0}
  demos:
    episodes: 80   # the demonstrations budget (here: the sweep file would win over a variant)
    file: outputs/demos/track_none_80.npz
