# wooden_easy: the stepping stone to `wooden`.
#
# The same playing area (276 x 231 mm) and walls 4-5 mm thick, but three wide galleries instead of
# a comb, 18 holes instead of 49, a course of about 1 m, and no passage narrower than 16.5 mm
# (3.8 mm more than the 12.7 mm ball). Coordinates: mm, origin at the area's centre, +x right,
# +y up.
name: wooden_easy
units: mm
size: [276, 231]
# What a plan keeps on this board: the default 1 mm from walls, 0.5 mm outside the holes (the
# course passes them that close).
hole_margin: 0.5

walls:                                  # [x_min, y_min, x_max, y_max]
  - [-138, 60, 121, 64.5]               # upper shelf; its end leaves a 17 mm slot to the frame
  - [-112, -5.5, 138, -1]               # lower shelf; open at the left (26 mm)
  - [-52.25, 81, -47.75, 115.5]         # top gallery: curtain, 16.5 mm above the shelf
  - [17.75, 30, 22.25, 60]              # middle gallery: baffle from the upper shelf
  - [-42.25, -70, -37.75, -5.5]         # bottom gallery: baffle from the lower shelf
  - [37.75, -115.5, 42.25, -45]         # bottom gallery: wall from the bottom frame

holes:                                  # [x, y, radius]
  # -- top gallery
  - [-100, 107.5, 7.5]
  - [-62, 100, 7.5]                     # straight on where the route dips under the curtain
  - [-25, 72.5, 7.5]                    # straight on out of the gap
  - [20, 106, 7.5]                      # the long straight: above ...
  - [50, 74, 7.5]                       # ... and below
  - [129, 106, 7.5]                     # the corner before the slot
  # -- middle gallery
  - [128, 18, 7.5]                      # straight on out of the slot
  - [85, 8, 7.5]
  - [40, 40, 7.5]
  - [-50, 50, 7.5]
  - [-70, 20, 7.5]
  - [-128, 42, 7.5]                     # the corner into the bottom gallery
  # -- bottom gallery
  - [-129, -107, 7.5]                   # outside of the turn
  - [-40, -106, 7.5]                    # under the baffle
  - [-20, -55, 7.5]
  - [40, -13.5, 7.5]                    # over the wall
  - [88, -55, 7.5]
  - [100, -106, 7.5]                    # beside the goal

start: [-120, 95]
goal: [118, -95]

course:                                 # the route a person would draw, start to goal
  # top gallery, to the right
  - [-120, 95]                          # start
  - [-75, 95]
  - [-60, 72.75]
  - [-40, 72.75]                        # under the curtain
  - [-20, 90]
  - [80, 90]
  - [112, 82]
  - [129.5, 72]
  - [129.5, 45]                         # down the slot
  # middle gallery, to the left
  - [105, 20]
  - [0, 20]                             # under the baffle
  - [-20, 35]
  - [-95, 35]
  - [-125, 15]
  # bottom gallery, to the right
  - [-125, -20]
  - [-110, -92]
  - [-20, -92]                          # under the baffle
  - [0, -60]
  - [20, -25]
  - [60, -25]                           # over the wall
  - [80, -85]
  - [118, -95]                          # goal
