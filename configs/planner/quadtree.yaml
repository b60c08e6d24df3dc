# quadtree free leaves (reference 2.7.3)
# planners.build(name, maze, **the other keys)
name: quadtree
min_px: 1   # smallest leaf side, pixels
