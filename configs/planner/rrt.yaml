# rapidly exploring random tree (reference 2.7.4)
# planners.build(name, maze, **the other keys)
name: rrt
iterations: null   # sampling iterations (tree grows by at most one node each); null: 8 x prm's samples (at most 20 000)
step: null   # maximum step, metres; null: twice the typical free width
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
