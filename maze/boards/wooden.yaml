# wooden: a real-size wooden labyrinth of our own design.
#
# The classic playing area (276 x 231 mm) with the steel ball of 12.7 mm. Walls are strips 4-5 mm
# thick (the frame around the area is implicit); 49 round holes of 7.5 mm radius sit beside the
# route, at the outside of turns and along the straights, where a ball that overshoots falls in.
# Three passages are only 0.6-0.8 mm wider than the ball (N1, N2, N3 below).
#
# The route: along the top gallery to the right (under a low curtain, N1), down a slot beside
# the frame (N2), back to the left through the zig-zag gallery, then up and down the six columns
# of the comb (over a low wall, N3) to the goal in the last column. Two blind alleys (D1, D2)
# open off the comb's columns. Coordinates: mm, origin at the area's centre, +x right, +y up.
name: wooden
units: mm
size: [276, 231]
# What a plan keeps on this board: the ball's radius + 0.1 mm from walls (the narrow passages leave
# 0.3-0.4 mm on each side) and 0.5 mm outside the holes (the course passes them that close).
margin: 0.1
hole_margin: 0.5

walls:                                  # [x_min, y_min, x_max, y_max]
  # -- the two shelves that split the board into top gallery, zig-zag gallery and comb
  - [-138, 70, 124.5, 74.5]             # upper shelf; its end leaves N2: 13.5 mm to the frame
  - [-95.75, 25, 138, 29.5]             # lower shelf; open at the left into the comb
  # -- top gallery (y 74.5 .. 115.5)
  - [-62.25, 87.9, -57.75, 115.5]       # curtain from the top frame; under it N1: 13.4 mm
  - [20, 74.5, 24.5, 96]                # step: the route climbs over it
  # -- zig-zag gallery (y 29.5 .. 70): baffles alternately from below and above
  - [85, 29.5, 89.5, 52]                # baffle up
  - [35, 47, 39.5, 70]                  # baffle down
  - [-15, 29.5, -10.5, 52]              # baffle up
  - [-65, 47, -60.5, 70]                # baffle down
  # -- the comb (y -115.5 .. 25): six columns C1..C6, left to right
  - [-95.75, -78, -91.25, 25]           # C1|C2, hangs from the lower shelf
  - [-49, -115.5, -44.5, -12]           # C2|C3, stands on the bottom frame
  - [-2.25, -78, 2.25, 25]              # C3|C4, hangs
  - [44.5, -115.5, 49, 11.7]            # C4|C5, stands; over it N3: 13.3 mm to the shelf
  - [91.25, -78, 95.75, 25]             # C5|C6, hangs
  - [-25.5, -20, -20.5, 25]             # D1: splits the top of C3, the right half is blind
  - [68, -15, 73, 25]                   # D2: splits the top of C5, the right half is blind
  # -- ledges: short strips from a column's side that make the ball swerve
  - [-138, -30.5, -124, -26.5]          # C1, from the left frame
  - [-62, -37, -49, -33]                # C2, from its right wall
  - [-14, -60, -2.25, -56]              # C3, from its right wall
  - [2.25, -44, 14, -40]                # C4, from its left wall
  - [49, -77, 58, -73]                  # C5, from its left wall
  - [124, -62, 138, -58]                # C6, from the right frame

holes:                                  # [x, y, radius]
  # -- top gallery
  - [-127, 83, 7.5]                     # under the start
  - [-105, 83, 7.5]
  - [-80, 101, 7.5]                     # straight on where the route dips to N1
  - [-31, 82.5, 7.5]                    # straight on out of N1
  - [0, 85, 7.5]                        # before the step
  - [38, 84, 7.5]                       # behind the step
  - [75, 107.5, 7.5]                    # the long straight: above ...
  - [88, 82.5, 7.5]                     # ... below ...
  - [100, 107.5, 7.5]                   # ... and above again
  - [129.5, 107, 7.5]                   # the corner before N2
  # -- zig-zag gallery
  - [130, 37.5, 7.5]                    # straight on out of N2
  - [105, 38, 7.5]
  - [72, 38, 7.5]
  - [49, 62, 7.5]
  - [26, 62, 7.5]
  - [-2.5, 38, 7.5]
  - [-23, 38.5, 7.5]
  - [-52, 62, 7.5]
  - [-95, 62, 7.5]
  - [-129, 55, 7.5]                     # the corner into the comb
  # -- C1 (down)
  - [-117, -15, 7.5]                    # in the middle: pass it on the right
  - [-130, -45, 7.5]                    # under the ledge
  - [-104, -60, 7.5]
  - [-129.5, -107, 7.5]                 # outside of the turn
  - [-93.5, -107.5, 7.5]                # under C1|C2
  # -- C2 (up)
  - [-83, -80, 7.5]
  - [-70, -50, 7.5]                     # in the middle: pass it on the left
  - [-57, -22, 7.5]                     # over the ledge
  - [-83, 17, 7.5]                      # outside of the turn
  - [-46.75, 17, 7.5]                   # over C2|C3
  # -- C3 (down)
  - [-11.4, 16.5, 7.5]                  # at the end of the blind alley D1
  - [-23.4, -45, 7.5]                   # in the middle
  - [-36.5, -70, 7.5]
  - [-36.5, -107.5, 7.5]                # outside of the turn
  - [0, -107.5, 7.5]                    # under C3|C4
  # -- C4 (up)
  - [10.5, -82, 7.5]
  - [36.5, -55, 7.5]
  - [23, -28, 7.5]                      # in the middle: pass it on the right
  - [10.5, 17, 7.5]                     # outside of the turn into N3
  # -- C5 (down)
  - [81.9, 16.5, 7.5]                   # at the end of the blind alley D2
  - [70, -38, 7.5]                      # in the middle
  - [83, -62, 7.5]
  - [57, -85, 7.5]                      # under the ledge
  - [93.5, -107.5, 7.5]                 # under C5|C6
  # -- C6 (up to the goal)
  - [129.5, -107, 7.5]                  # outside of the turn
  - [104, -75, 7.5]
  - [130, -50, 7.5]                     # over the ledge
  - [117, -25, 7.5]                     # in the middle: pass it on the right
  - [104, 10, 7.5]                      # beside the goal

start: [-122, 100]
goal: [117, 5]

course:                                 # the route a person would draw, start to goal
  # top gallery, to the right
  - [-122, 100]                         # start
  - [-100, 100]
  - [-75, 81.2]
  - [-47, 81.2]                         # through N1
  - [-25, 100]
  - [5, 105.75]
  - [40, 105.75]                        # over the step
  - [60, 92]
  - [112, 92]                           # the long straight
  - [131.25, 80]
  - [131.25, 62]                        # down through N2
  # zig-zag gallery, to the left
  - [115, 61]
  - [78, 61]
  - [58, 38.25]
  - [20, 38.25]
  - [0, 61]
  - [-30, 61]
  - [-48, 38.25]
  - [-82, 38.25]
  - [-114, 38]
  # C1 down
  - [-117, 8]
  - [-105.5, -15]
  - [-115, -45]
  - [-119, -70]
  - [-117, -97]
  # C2 up
  - [-75, -95]
  - [-68, -82]
  - [-81.4, -50]
  - [-75, -22]
  - [-66, 6.5]
  # C3 down
  - [-34.75, 6.5]
  - [-34.75, -25]
  - [-34.75, -50]
  - [-24, -72]
  - [-20, -97]
  # C4 up
  - [25, -97]
  - [26, -80]
  - [20, -55]
  - [34.5, -28]
  - [30, 18.35]
  # C5 down
  - [58.5, 18.35]                       # through N3
  - [58.5, -20]
  - [58.5, -38]
  - [68, -62]
  - [72, -97]
  # C6 up
  - [117, -97]
  - [120, -75]
  - [112, -50]
  - [128, -25]
  - [117, 5]                            # goal
