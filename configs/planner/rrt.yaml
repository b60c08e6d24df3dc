# rapidly exploring random tree (reference 2.7.4)
# planners.build(name, maze, **the other keys)
name: rrt
iterations: null   # sampling iterations (tree grows by at most one node each); null: 8 x prm's samples (at most 20 000)
step: null   # maximum step, metres; null: twice the typical free width
