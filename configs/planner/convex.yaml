# planners.build('convex', maze, **params): parameters of the convex planner
name: convex
