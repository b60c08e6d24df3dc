# fixations and saccades with a square fovea (algorithm 1)
# planners.build(name, maze, **the other keys)
name: curiosity
fovea: 0.1   # fovea side, metres (made an odd number of raster pixels)
merge: 0.25   # a border target within merge * fovea of a visible node goes to that node
min_pocket: 2.5e-5   # hidden pockets smaller than this (square metres) are ignored
