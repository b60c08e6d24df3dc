# planners.build('attraction', maze, **params): parameters of the attraction planner
name: attraction
blur_cells: 1.5
top: 0.2
