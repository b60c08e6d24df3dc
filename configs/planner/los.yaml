# planners.build('los', maze, **params): parameters of the los planner
name: los
