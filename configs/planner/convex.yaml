# rectangular convex regions, centres and gateways (algorithm 2)
# planners.build(name, maze, **the other keys)
name: convex
link_gateways: true   # join a region's gateways to each other (they see each other across it)
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
