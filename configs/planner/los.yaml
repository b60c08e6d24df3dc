# mutual line-of-sight regions (reference 4.1.4)
# planners.build(name, maze, **the other keys)
name: los
link_gateways: true   # join a region's gateways to each other (they see each other across it)
