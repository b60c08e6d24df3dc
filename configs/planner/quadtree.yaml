# quadtree free leaves (reference 2.7.3)
# planners.build(name, maze, **the other keys)
name: quadtree
min_size: 0.0   # smallest leaf side, metres (at least one raster pixel)
