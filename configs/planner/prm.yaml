# planners.build('prm', maze, **params): parameters of the prm planner
name: prm
samples: 400
k: 10
radius_cells: null
