"""The world: layouts, the PyBullet board and ball, the Gymnasium goal env, pictures.

Importing this package registers the env ids ``Labyrinth-v0``, ``LabyrinthLocal-v0``,
``LabyrinthDense-v0`` (dense geodesic reward) and ``LabyrinthPixels-v0`` (camera frames in)
(the env module, and PyBullet with it, is imported only when an env is made).
"""

import gymnasium as gym

from maze.generate import generate
from maze.layout import LayoutError, Maze, load_maze

__all__ = ["Maze", "LayoutError", "generate", "load_maze", "register_envs"]


def register_envs() -> None:
    """Register the env ids with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import WrapperSpec

    # gym.make(id, max_episode_steps=N) adds a TimeLimit; this wrapper, applied after it, lets
    # that limit decide (see maze.env.DeferToTimeLimit).
    defer = WrapperSpec(name="DeferToTimeLimit", entry_point="maze.env:DeferToTimeLimit",
                        kwargs={})
    for env_id, entry, kwargs in (
        ("Labyrinth-v0", "maze.env:LabyrinthEnv", {}),
        ("LabyrinthLocal-v0", "maze.env:LabyrinthLocalEnv", {}),
        ("LabyrinthDense-v0", "maze.env:LabyrinthEnv", {"reward_type": "dense"}),
        ("LabyrinthPixels-v0", "maze.pixels:LabyrinthPixelsEnv", {}),
    ):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, kwargs=kwargs,
                         additional_wrappers=(defer,))


register_envs()
