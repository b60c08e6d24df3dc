# @package _global_
# Observation ablation: a 9 x 9 egocentric patch of 4 mm cells (walls, holes) instead of rays.
variant: patch_bcq
task:
  env:
    sensing: {rays: 0, patch: 9, patch_cell: 0.004}
  demos:
    episodes: 80   # the demonstrations budget (here: the sweep file would win over a variant)
    file: outputs/demos/track_patch_80.npz
