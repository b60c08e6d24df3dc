# @package _global_
# The learned low level as shipped: rays to walls and holes, demonstrations with BC + Q-filter.
variant: rays_bcq
task:
  demos:
    file: outputs/demos/track_rays_80.npz
