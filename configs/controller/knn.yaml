# Learnt dynamics clusters + k-nearest-neighbour lookup (reference, section 4.2.2).
name: knn
horizon: 0.3       # s: desired acceleration carries the ball onto the target in this time
max_acc: 0.5       # m/s^2: desired accelerations are limited to this norm
clip_deg: 8.0      # the reference's safety clip of the looked-up command
n_clusters: 100    # k-means clusters of (acc_x, acc_y, cmd_x, cmd_y)
k: 4               # clusters interpolated per lookup
n_commands: 1500   # random commands held 75 steps each (cached per physics)
seed: 0
