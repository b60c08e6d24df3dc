"""LabyrinthPixels-v0 (maze/pixels.py): camera pictures as the observation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)


def test_pixels_env_observes_stacked_pictures_of_the_board():
    env = gym.make("LabyrinthPixels-v0", maze="classic", image_size=(48, 40), frames=2)
    try:
        space = env.observation_space["observation"]
        assert space.shape == (40, 48, 6) and space.dtype == np.uint8
        assert env.observation_space["desired_goal"].shape == (2,)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        assert np.array_equal(obs["observation"][..., :3], obs["observation"][..., 3:])
        first = obs["observation"][..., 3:].copy()
        prev = obs
        for _ in range(60):  # tilt: the ball rolls, the picture changes
            obs, reward, term, trunc, info = env.step(np.array([1.0, 0.0]))
            assert np.array_equal(obs["observation"][..., :3], prev["observation"][..., 3:])
            prev = obs
            if term or trunc:
                break
        assert env.observation_space.contains(obs)
        assert reward == env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"],
                                                      info)
        moved = np.abs(obs["observation"][..., 3:].astype(int) - first).sum(axis=2) > 60
        assert 3 <= moved.sum() < moved.size // 4  # the ball moved, the board stayed
    finally:
        env.close()


def test_pixels_env_refuses_bad_options():
    with pytest.raises(ValueError, match="frames"):
        gym.make("LabyrinthPixels-v0", maze="classic", frames=0)
    with pytest.raises(ValueError, match="image_size"):
        gym.make("LabyrinthPixels-v0", maze="classic", image_size=(0, 64))
