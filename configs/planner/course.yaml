# the layout's own course as the plan, checked against the C-space (metric boards with a course)
# planners.build(name, maze, **the other keys)
name: course
repair: true   # replace a segment that breaks a clearance by the shortest way round
strict: false   # true: refuse a course that breaks a clearance (the error names every segment)
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
