# A board seen by a camera (vision.map_from_image): the walls, holes, start (the ball) and
# goal (the green pad) read off one overhead image of a board with its fiducial markers.
#   python -m experiments.run maze=image maze.path=board.png +planner=convex
name: image
path: ???               # the image (PNG or JPEG, read with OpenCV)
size: [0.276, 0.231]    # m: the playing area (width, height) inside the board's frame
wall_height: 0.012      # m: height of the walls and the frame above the plate
