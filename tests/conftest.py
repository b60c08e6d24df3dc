"""Fixtures for the whole suite."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from controllers.dynamics import CACHE_ENV


@pytest.fixture(scope="session", autouse=True)
def dynamics_cache(tmp_path_factory):
    """Point ``$LABYRINTH_CACHE`` at a session temp dir, so no test reads or writes the user's."""
    path = tmp_path_factory.mktemp("labyrinth-cache")
    old = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(path)
    yield path
    if old is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = old


# Property tests draw the same examples on every run (CI included): a failure is reproducible
# and a pass means the same thing each time.
settings.register_profile("repeatable", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("repeatable")
