# planners.build('astar', maze, **params): parameters of the astar planner
name: astar
