# planners.build('curiosity', maze, **params): parameters of the curiosity planner
name: curiosity
fovea_cells: 5.0
merge: 0.25
min_pocket_px: 6
