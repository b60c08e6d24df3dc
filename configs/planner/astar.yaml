# A* over every free cell, 8-connected, octile heuristic (reference 2.7.1)
# planners.build(name, maze, **the other keys)
name: astar
spacing: null   # lattice pitch, metres; null: every free pixel of the C-space raster
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
