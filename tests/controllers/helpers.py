"""Helpers of the controller tests."""

from __future__ import annotations

import numpy as np

N_COMMANDS = 600  # random commands: a usable model in a few seconds of sampling


def drive(env, controller, start, goal, steps: int = 300, stop_on_success: bool = True):
    """Run ``controller`` from rest at ``start`` towards ``goal``; return per-step records.

    Returns:
        dict with ``distance (T,)`` m, ``speed (T,)`` m/s, ``success`` (first step within the
        env's tolerance or None), ``hits`` (wall contacts).
    """
    obs, info = env.reset(seed=0, options={"start": start, "goal": goal})
    controller.reset(obs)
    dist, speed, first = [], [], None
    for t in range(steps):
        action = controller.act(obs, np.asarray(goal))
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
        obs, _, _, _, info = env.step(action)
        dist.append(info["distance"])
        speed.append(info["speed"])
        if first is None and info["is_success"]:
            first = t + 1
            if stop_on_success:
                break
    return {"distance": np.array(dist), "speed": np.array(speed), "success": first,
            "hits": info["collisions"]}
