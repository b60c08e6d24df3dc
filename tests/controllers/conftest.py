"""Shared fixtures: the open-layout env (the dynamics cache is in tests/conftest.py)."""

from __future__ import annotations

import pytest


@pytest.fixture
def open_env():
    from maze.env import LabyrinthEnv

    env = LabyrinthEnv("open", max_steps=400)
    yield env
    env.close()
