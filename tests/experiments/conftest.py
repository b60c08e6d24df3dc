"""Hydra compose fixture for the experiment configs."""

from __future__ import annotations

import pytest
from hydra import compose, initialize
from hydra.core.global_hydra import GlobalHydra


@pytest.fixture
def compose_cfg():
    """``compose_cfg(config_name, overrides)`` -> a composed DictConfig; Hydra cleared after."""
    GlobalHydra.instance().clear()
    with initialize(version_base="1.3", config_path="../../configs"):
        yield lambda name="run", overrides=(): compose(config_name=name,
                                                       overrides=list(overrides))
    GlobalHydra.instance().clear()
