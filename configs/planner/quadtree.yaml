# planners.build('quadtree', maze, **params): parameters of the quadtree planner
name: quadtree
min_px: 1
