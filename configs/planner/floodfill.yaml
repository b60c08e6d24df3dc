# symmetric flood-fill regions (reference 4.1.4)
# planners.build(name, maze, **the other keys)
name: floodfill
link_gateways: true   # join a region's gateways to each other (they see each other across it)
