"""Hydra compose fixture for the experiment configs, and a temporary dynamics cache."""

from __future__ import annotations

import os

import pytest
from hydra import compose, initialize
from hydra.core.global_hydra import GlobalHydra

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
def compose_cfg():
    """``compose_cfg(config_name, overrides)`` -> a composed DictConfig; Hydra cleared after."""
    GlobalHydra.instance().clear()
    with initialize(version_base="1.3", config_path="../../configs"):
        yield lambda name="run", overrides=(): compose(config_name=name,
                                                       overrides=list(overrides))
    GlobalHydra.instance().clear()
