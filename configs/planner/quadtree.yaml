# quadtree free leaves (reference 2.7.3)
# planners.build(name, maze, **the other keys)
name: quadtree
min_size: 0.0   # smallest leaf side, metres (at least one raster pixel)
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
