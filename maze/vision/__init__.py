"""Seeing the board: an overhead camera frame -> a metric maze, and the ball tracked in frames."""
