# @package _global_
# The learned low level as shipped: rays to walls and holes, demonstrations with BC + Q-filter.
variant: rays_bcq
task:
  demos:
    episodes: 80   # the demonstrations budget (here: the sweep file would win over a variant)
    file: outputs/demos/track_rays_80.npz
