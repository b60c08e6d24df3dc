# rapidly exploring random tree (reference 2.7.4)
# planners.build(name, maze, **the other keys)
name: rrt
iterations: 1500   # sampling iterations (tree grows by at most one node each)
step: 0.04   # maximum step, metres
