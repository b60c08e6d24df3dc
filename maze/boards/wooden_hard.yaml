# wooden_hard: a real-size labyrinth of our own design, as hard as a competition board.
#
# The classic playing area (276 x 231 mm), the steel ball of 12.7 mm. A lattice of 10 x 8
# corridors between wall strips 4-5 mm thick, each column and row of its own width: narrow ones
# of 1.34-1.57 ball diameters, wide ones of 1.99-2.41 (17-30.5 mm). The course (76 waypoints,
# 1.95 m) winds through four parts: a serpentine (top left), a comb of five columns (bottom
# left), a lower gallery (bottom right) and a spiral that ends in its middle (top right). Two
# blind alleys open straight on beyond the serpentine's turns on the right.
#
# 46 round holes of 7-7.5 mm radius: 18 of them just beyond a turn, on its outer side, their
# edge 3.2-4.8 mm from the corner, where a ball that overshoots falls in ("beyond turn k": the
# course's waypoint k); the rest beside the course, at least 1.2 mm from it. Three gates
# (N1-N3) leave the ball 0.25, 0.30 and 0.35 mm a side.
#
# Coordinates: mm, origin at the area's centre, +x right, +y up. Measure it with
# `python -m maze.suite --figures wooden_hard`.
name: wooden_hard
units: mm
size: [276, 231]
# What a plan keeps on this board: the ball's radius + 0.1 mm from walls (N1 leaves 0.25 mm a
# side: the plan keeps 0.3 mm of room there) and 1 mm outside the holes.
margin: 0.1
hole_margin: 1.0

walls:                                  # [x_min, y_min, x_max, y_max]
  # -- strips on the vertical lattice lines, left to right
  - [-110.24, -90.27, -105.74, 7.56]
  - [-88.7, -115.5, -84.7, -27.98]
  - [-56.93, -90.27, -52.43, 7.56]
  - [-35.4, 58.53, -30.4, 86.29]
  - [-35.4, 2.56, -30.4, 30.65]
  - [-35.4, -115.5, -30.4, -27.98]
  - [-2.63, -90.27, 1.87, 115.5]
  - [29.63, 2.56, 33.63, 86.29]
  - [51.3, 26.15, 55.8, 63.03]
  - [83.57, 2.56, 87.57, 63.03]
  - [105.24, -31.98, 110.24, 86.29]
  # -- strips on the horizontal lattice lines, top to bottom
  - [-138, 82.29, -52.43, 86.29]
  - [29.63, 82.29, 110.24, 86.29]
  - [-110.24, 58.53, 1.87, 63.03]
  - [51.3, 58.53, 87.57, 63.03]
  - [-138, 26.15, -52.43, 30.65]
  - [-110.24, 2.56, 1.87, 7.56]
  - [29.63, 2.56, 87.57, 7.56]
  - [-2.63, -31.98, 110.24, -27.98]
  - [29.63, -56.4, 138, -51.9]
  - [-2.63, -90.27, 110.24, -86.27]
  # -- gates: two stubs across a straight each
  - [-99.47, 26.15, -94.97, 43.43]      # N1, one side
  - [-99.47, 56.63, -94.97, 63.03]      # N1, the other
  - [-88.7, -44.19, -82.85, -39.69]     # N2, one side
  - [-69.55, -44.19, -52.43, -39.69]    # N2, the other
  - [67.43, -90.27, 71.93, -84.47]      # N3, one side
  - [67.43, -71.07, 71.93, -51.9]       # N3, the other

holes:                                  # [x, y, radius]
  - [-110.48, 104.07, 7.1]
  - [-78.52, 106.29, 7.2]
  - [-34.1, 99.37, 7.4]                 # beyond turn 3, 3.4 mm from the corner
  - [-56.07, 105.55, 7.2]
  - [-130.11, 74.35, 7.3]               # beyond turn 7, 4.1 mm from the corner
  - [-123.69, 40.96, 7.1]               # beyond turn 8, 3.2 mm from the corner
  - [-58.7, 41.69, 7.1]
  - [-32.11, 50.38, 7.1]                # beyond turn 11, 4.7 mm from the corner
  - [-130.09, 18.21, 7.1]               # beyond turn 15, 4.3 mm from the corner
  - [-129.42, -30.46, 7.1]
  - [-129.63, -51, 7.3]
  - [-129.24, -75.53, 7.4]
  - [-125.83, -107.86, 7]               # beyond turn 19, 4.5 mm from the corner
  - [-107.25, -107.28, 7.3]
  - [-97.38, -7.8, 7.1]                 # beyond turn 23, 4.6 mm from the corner
  - [-65.38, -17.23, 7.5]               # beyond turn 24, 3.6 mm from the corner
  - [-78.68, -8.07, 7.5]
  - [-64.49, -86.6, 7]
  - [-44.07, -8.35, 7.2]                # beyond turn 31, 3.9 mm from the corner
  - [-11.1, -17.65, 7.2]                # beyond turn 32, 3.8 mm from the corner
  - [-11.06, -49.28, 7.1]
  - [-11.75, -34.13, 7.1]
  - [102.43, -107.07, 7.1]
  - [127.47, -106.14, 7]                # beyond turn 40, 4.4 mm from the corner
  - [129.23, -89.27, 7.1]
  - [119.4, -66.22, 7.1]                # beyond turn 41, 4.5 mm from the corner
  - [100.29, -67.62, 7]
  - [52.02, -66.35, 7]
  - [10.53, -78.3, 7]                   # beyond turn 45, 3.6 mm from the corner
  - [10.45, -60.35, 7.2]
  - [129.1, -43.82, 7]                  # beyond turn 50, 3.4 mm from the corner
  - [129.84, 4.31, 7.4]
  - [127.52, 29.59, 7]
  - [119.01, 105.8, 7.4]                # beyond turn 55, 3.6 mm from the corner
  - [127.6, 87.77, 7.3]
  - [98.06, 103.72, 7.5]
  - [73.03, 107.39, 7.1]
  - [38.07, 104.11, 7.5]
  - [9.76, 96.59, 7.2]                  # beyond turn 59, 4.3 mm from the corner
  - [12.3, 67.25, 7.1]
  - [12.17, 18.54, 7.1]
  - [16.72, -15.45, 7.2]                # beyond turn 63, 3.3 mm from the corner
  - [48.91, -14.97, 7.3]
  - [66.45, -17.81, 7.4]
  - [94.58, -15.65, 7]
  - [74.96, 16.45, 7.4]                 # beyond turn 74, 3.3 mm from the corner

course:                                 # the route a person would draw, start to goal;
                                        # start and goal are its ends
  # the serpentine, top left: four galleries, right and back
  - [-124.12, 94.79]                    # start
  - [-97.22, 94.79]
  - [-70.82, 94.79]
  - [-43.93, 94.79]
  - [-43.93, 73.79]
  - [-70.82, 73.79]
  - [-97.22, 73.79]
  - [-118.74, 73.79]
  - [-118.74, 50.03]
  - [-97.22, 50.03]
  - [-70.82, 50.03]
  - [-43.93, 50.03]
  - [-43.93, 17.65]
  - [-70.82, 17.65]
  - [-97.22, 17.65]
  - [-118.74, 17.65]
  # the comb, bottom left: five columns, down and up
  - [-118.74, -12.71]
  - [-118.74, -41.94]
  - [-118.74, -71.34]
  - [-118.74, -98.77]
  - [-97.24, -98.77]
  - [-97.24, -71.34]
  - [-97.24, -41.94]
  - [-97.24, -19.48]
  - [-76.2, -19.48]
  - [-76.2, -41.94]
  - [-76.2, -71.34]
  - [-76.2, -98.77]
  - [-43.93, -98.77]
  - [-43.93, -71.34]
  - [-43.93, -41.94]
  - [-43.93, -19.48]
  - [-21.9, -19.48]
  - [-21.9, -41.94]
  - [-21.9, -71.34]
  - [-21.9, -98.77]
  # the lower gallery, bottom right: right, back left, right again
  - [15.75, -98.77]
  - [42.46, -98.77]
  - [69.68, -98.77]
  - [96.4, -98.77]
  - [118.74, -98.77]
  - [118.74, -77.77]
  - [96.4, -77.77]
  - [69.68, -77.77]
  - [42.46, -77.77]
  - [21.13, -77.77]
  - [21.13, -43.4]
  - [42.46, -43.4]
  - [69.68, -43.4]
  - [96.4, -43.4]
  - [118.74, -43.4]
  # the spiral, top right: up the right side, round and round to the middle
  - [118.74, -12.71]
  - [118.74, 16.86]
  - [118.74, 44.59]
  - [118.74, 72.66]
  - [118.74, 94.79]
  - [96.4, 94.79]
  - [69.68, 94.79]
  - [42.46, 94.79]
  - [21.13, 94.79]
  - [21.13, 72.66]
  - [21.13, 44.59]
  - [21.13, 16.86]
  - [21.13, -5.94]
  - [42.46, -5.94]
  - [69.68, -5.94]
  - [96.07, -5.94]
  - [96.07, 16.86]
  - [96.07, 44.59]
  - [96.07, 71.53]
  - [69.68, 71.53]
  - [42.8, 71.53]
  - [42.8, 44.59]
  - [42.8, 17.65]
  - [64.3, 17.65]
  - [64.3, 44.59]                       # goal, in the spiral's middle
