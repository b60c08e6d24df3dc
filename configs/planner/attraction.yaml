# attraction points of blurred free space in rectangular regions (algorithm 3)
# planners.build(name, maze, **the other keys)
name: attraction
blur: 0.03   # box-filter side, metres (algorithm 3's blur)
top: 0.2   # share of each region's brightest pixels kept
link_gateways: true   # join a region's gateways to each other (they see each other across it)
keep_gateways: true   # keep gateways in the graph (false: only where attraction points do not see each other)
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
