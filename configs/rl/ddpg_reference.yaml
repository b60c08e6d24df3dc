# The reference's aggressive HER (section 4.2.4): every transition replayed once more with the
# ball's next position as its goal and a full reward. Otherwise as rl/ddpg.yaml.
defaults:
  - ddpg
  - _self_

replay:
  strategy: next
  k: 1
