# probabilistic roadmap (reference 2.7.2)
# planners.build(name, maze, **the other keys)
name: prm
samples: null   # uniform samples over the free space; null: 4 per square of the typical free width
k: 10   # nearest neighbours tried per sample
radius: null   # also join samples this close (metres); null: k-nearest only
clearance: null       # m the ball centre keeps from walls and the frame (null: the ball radius
                      # + the layout's margin); planner.clearance=0.00635 sets it
hole_clearance: null  # m it keeps outside every hole's edge (null: the layout's hole margin)
