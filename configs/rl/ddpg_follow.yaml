# DDPG + HER with demonstrations for task=track_follow: as rl/ddpg_demo.yaml (BC + Q-filter, a
# costly fall), with the ball's next position as the relabelled goal (each goal is where the
# reference is at the next decision).
defaults:
  - ddpg_demo
  - _self_

replay:
  strategy: next
  k: 1
