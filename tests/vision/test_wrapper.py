"""vision/wrapper.py: the tracked ball in the env's observation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze as _maze  # noqa: F401  (registers the env ids)
from tests.vision.conftest import MM, TRACK_CAMERA
from vision import CameraObservation, map_from_image


# ---------------------------------------------------------------------------- the wrapper
def test_the_camera_observation_keeps_the_env_layout(strips):
    from controllers import read_state

    inner = gym.make("Labyrinth-v0", maze=strips)
    env = CameraObservation(inner, camera=TRACK_CAMERA)
    assert env.observation_space == inner.observation_space
    obs, info = env.reset(seed=0)
    assert obs["observation"].dtype == np.float32 and obs["observation"].shape == (16,)
    errs = []
    for _ in range(60):
        obs, _, terminated, truncated, info = env.step(np.array([0.6, 0.3], np.float32))
        base = env.unwrapped
        v = info["vision"]
        # Tilts are the encoders' (untouched); the positions are the tracked ball's.
        assert np.allclose(obs["observation"][8:16].reshape(4, 2)[-1], base.board.tilt(),
                           atol=1e-6)
        assert np.array_equal(obs["achieved_goal"], obs["observation"][6:8])
        state = read_state(obs["observation"], base.dt)
        assert np.allclose(state.vel, v["velocity"], atol=2e-3)  # differences read the filter
        errs.append(np.linalg.norm(obs["achieved_goal"] - v["true_position"]))
        if terminated or truncated:
            break
    # One at reset, then 60 a second, each delivered a frame late.
    assert abs(v["frames"] - 0.6 * len(errs)) <= 1.0
    assert v["lost"] == 0
    assert np.median(errs) < 1 * MM and max(errs) < 3 * MM
    env.close()


def test_a_camera_that_cannot_see_the_ball_is_refused_at_reset(strips):
    env = CameraObservation(gym.make("Labyrinth-v0", maze=strips),
                            camera={**TRACK_CAMERA, "exposure": 4.0})
    with pytest.raises(RuntimeError, match="does not see the ball"):
        env.reset(seed=0)
    env.close()


@pytest.mark.slow
def test_the_agent_plans_on_what_it_saw_and_steers_from_pixels(strips, frames):
    from controllers import PlanFollower, make_controller

    seen = map_from_image(frames["from -y"][0], strips.size_m)
    env = CameraObservation(gym.make("Labyrinth-v0", maze=strips, max_episode_steps=1500),
                            camera=TRACK_CAMERA)
    follower = PlanFollower(maze=seen, planner="convex", low=make_controller("mpc", env=env))
    obs, info = env.reset(seed=0, options={"start": (-0.12, -0.1), "goal": (-0.12, 0.02)})
    follower.reset(obs)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(follower.act(obs))
        done = terminated or truncated
    assert info["is_success"] and info["vision"]["lost"] == 0
    env.close()
