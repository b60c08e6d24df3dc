# planners.build('floodfill', maze, **params): parameters of the floodfill planner
name: floodfill
