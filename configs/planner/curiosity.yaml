# fixations and saccades with a square fovea (algorithm 1)
# planners.build(name, maze, **the other keys)
name: curiosity
fovea: 0.1   # fovea side, metres (made an odd number of raster pixels)
merge: 0.25   # a border target within merge * fovea of a visible node goes to that node
min_pocket: 2.5e-5   # hidden pockets smaller than this (square metres) are ignored
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
