# A* over every free cell, 8-connected, octile heuristic (reference 2.7.1)
# planners.build(name, maze, **the other keys)
name: astar
spacing: null   # lattice pitch, metres; null: every free pixel of the C-space raster
