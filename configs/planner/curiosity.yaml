# fixations and saccades with a square fovea (algorithm 1)
# planners.build(name, maze, **the other keys)
name: curiosity
fovea_cells: 5.0   # fovea side, maze cells (made an odd number of pixels)
merge: 0.25   # a border target within merge * fovea of a visible node goes to that node
min_pocket_px: 6   # hidden pockets smaller than this many pixels are ignored
