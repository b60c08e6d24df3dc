# planners.build('rrt', maze, **params): parameters of the rrt planner
name: rrt
iterations: 1500
step_cells: 2.0
