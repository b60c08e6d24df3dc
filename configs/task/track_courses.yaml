# task=track with whole hard courses: besides its hops at any angle on the open board, the
# lattices and the boards with holes, hops that follow the plan of a hard board's course
# (maze.generate.hard_board: corridors of 1.3-2.5 ball diameters, holes of 7-7.5 mm just beyond
# the turns, passages of 0.2-0.4 mm a side). On these the ball starts at rest at a point of the
# `course` planner's plan and each goal is the farthest point up to a hop's length ahead along it
# in clear sight, passed in the plan's direction no faster than its speed profile
# (maze.path_hops): the stretches, turns and holes a plan follower leads the low level past.
# Seeds 2100 and up: the suite's hard family uses 1-8 (and holds 6-8 out of all tuning).
# One stage of group weights (rl.curriculum): the courses are played most.
defaults:
  - track
  - _self_

name: track_courses
courses:                 # hard boards; hops along the plan of their course
  - {seed: 2100, count: 3, size: [0.276, 0.231]}
curriculum:
  - weights: {layouts: 1, lattices: 2, boards: 2, courses: 4}
