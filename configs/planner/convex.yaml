# rectangular convex regions, centres and gateways (algorithm 2)
# planners.build(name, maze, **the other keys)
name: convex
link_gateways: true   # join a region's gateways to each other (they see each other across it)
