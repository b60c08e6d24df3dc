"""Shared fixtures: a temporary dynamics cache and the open-layout env."""

from __future__ import annotations

import os

import pytest

from controllers.dynamics import CACHE_ENV


@pytest.fixture(scope="session", autouse=True)
def dynamics_cache(tmp_path_factory):
    """Point ``$LABYRINTH_CACHE`` at a session temp dir (never the user's cache)."""
    path = tmp_path_factory.mktemp("labyrinth-cache")
    old = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(path)
    yield path
    if old is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = old


@pytest.fixture
def open_env():
    from maze.env import LabyrinthEnv

    env = LabyrinthEnv("open", max_steps=400)
    yield env
    env.close()
