"""Stable-Baselines3 next to our agent: an SB3 policy as a low level behind a planner.

SB3 is the optional ``[bench]`` extra (``pip install -e .[bench]``; the ``dev`` extra has it
too, for the tests). A model trained with HER on ``LabyrinthLocal-v0`` reads the env's dict
observation with the goal it should reach in ``desired_goal``; behind a
:class:`controllers.PlanFollower` that goal is the current waypoint::

    from stable_baselines3 import TD3
    from controllers import PlanFollower
    from rl.sb3 import SB3LowLevel

    model = TD3.load("td3_her_local.zip")
    follower = PlanFollower(maze=m, planner="convex", low=SB3LowLevel(model), env=env)

A whole SB3 policy (no planner) needs no adapter: :func:`experiments.evaluate` drives any
object with ``predict`` or ``act(obs)`` itself.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

SB3_EXTRA = ("stable-baselines3 is not installed; install the benchmark extra: "
             "pip install -e .[bench]")


def import_sb3():
    """The ``stable_baselines3`` module, or an ImportError naming the extra that installs it."""
    try:
        import stable_baselines3
    except ImportError as err:
        raise ImportError(SB3_EXTRA) from err
    return stable_baselines3


class SB3LowLevel:
    """A goal-conditioned SB3 model (``predict`` on a goal env's dict observation) as a low
    level: ``act(obs, target_xy)`` asks it for the action towards ``target_xy``.

    Args:
        model: an SB3 model trained on a goal env with ``observation``, ``achieved_goal`` and
            ``desired_goal`` keys (e.g. TD3 + HER on ``LabyrinthLocal-v0``).
        deterministic: act without exploration noise.

    A model trained with velocity goals (goal size 4) is handed the target at rest.
    """

    def __init__(self, model, deterministic: bool = True) -> None:
        if not callable(getattr(model, "predict", None)):
            raise TypeError(f"SB3LowLevel needs a model with predict(), got "
                            f"{type(model).__name__}")
        space = getattr(model, "observation_space", None)
        keys = set(space.spaces) if isinstance(space, gym.spaces.Dict) else set()
        if not {"observation", "achieved_goal", "desired_goal"} <= keys:
            raise ValueError(f"SB3LowLevel needs a model of a goal env (observation, "
                             f"achieved_goal and desired_goal keys); this one observes "
                             f"{sorted(keys) or space}")
        self.model = model
        self.deterministic = bool(deterministic)
        self.goal_size = int(space["desired_goal"].shape[0])

    def reset(self, obs: dict) -> None:
        del obs

    def act(self, obs: dict, target_xy) -> np.ndarray:
        """The model's action for ``obs`` with ``target_xy`` ``(2,)`` (m) as its goal."""
        goal = np.zeros(self.goal_size, dtype=np.float32)
        goal[:2] = np.asarray(target_xy, dtype=np.float32)[:2]
        ach = np.zeros(self.goal_size, dtype=np.float32)
        got = np.asarray(obs["achieved_goal"], dtype=np.float32)
        ach[: min(len(got), self.goal_size)] = got[: self.goal_size]
        action, _ = self.model.predict({"observation": obs["observation"], "achieved_goal": ach,
                                        "desired_goal": goal}, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float64).reshape(-1)
