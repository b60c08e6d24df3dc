"""Map a board from one overhead picture, then plan on the map.

    python examples/map_from_photo.py                        # a picture of the wooden board
    python examples/map_from_photo.py --image board.png --size 0.276 0.231

Without --image the picture is taken by the simulated camera (and saved as --save), so the
seen map can be compared with the true board.
"""
import argparse

import gymnasium as gym
import imageio.v3 as iio

import maze
import planners
from maze.vision import map_from_image

parser = argparse.ArgumentParser()
parser.add_argument("--image", default=None, help="an overhead picture of a board")
parser.add_argument("--size", type=float, nargs=2, default=(0.276, 0.231),
                    help="the playing area, width and height in metres")
parser.add_argument("--save", default="board.png", help="where the simulated picture goes")
args = parser.parse_args()

truth = None
if args.image is None:
    truth = maze.Maze.named("wooden")
    env = gym.make("Labyrinth-v0", maze=truth, render_mode="rgb_array",
                   render_size=(1024, 1024))
    env.reset(seed=0)
    iio.imwrite(args.save, env.render())
    env.close()
    args.image, args.size = args.save, truth.size_m
seen = map_from_image(iio.imread(args.image), size=tuple(args.size))
walls, holes = len(seen.geometry.walls), len(seen.geometry.holes)
print(f"seen: {walls} wall rectangles, {holes} holes on {seen.size_m[0]:.3f} x "
      f"{seen.size_m[1]:.3f} m" + (f" (the board has {len(truth.geometry.holes)} holes)"
                                   if truth is not None else ""))
graph = planners.build("convex", seen)
print(f"convex planner on the seen map: {len(graph.nodes)} nodes")
