"""The dynamics sample cache (controllers/dynamics.py) heals: a damaged file is named, moved
aside and rebuilt, and a cache that cannot be written costs only the caching."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from controllers import make_controller
from controllers.base import Physics
from controllers.dynamics import CACHE_ENV, SamplePlan, load_or_collect
from experiments.faults import damage

PLAN = SamplePlan(n_commands=6, hold_steps=12, settle_steps=2)


@pytest.fixture(scope="module")
def fresh():
    """The samples as a first collection in an empty cache gives them, and the cache file."""
    return load_or_collect(Physics.default("steel"), PLAN, directory=None)


@pytest.mark.parametrize("how", ["cut short", "empty", "text", "a folder", "wrong shapes",
                                 "another key", "NaN samples", "no meta"])
def test_a_damaged_cache_file_is_named_moved_aside_and_rebuilt(tmp_path, fresh, how, caplog):
    path = tmp_path / f"dynamics-{fresh.key}.npz"
    load_or_collect(Physics.default("steel"), PLAN, tmp_path)
    damage(path, how)
    with caplog.at_level(logging.WARNING, logger="controllers.dynamics"):
        got = load_or_collect(Physics.default("steel"), PLAN, tmp_path)
    np.testing.assert_array_equal(got.pos, fresh.pos)  # rebuilt: the same seeded samples
    np.testing.assert_array_equal(got.command, fresh.command)
    warning = " ".join(r.getMessage() for r in caplog.records)
    assert str(path) in warning and "damaged" in warning
    if how != "a folder":
        aside = list(tmp_path.glob(f"{path.name}.damaged-*"))
        assert len(aside) == 1 and aside[0].name in warning
    again = load_or_collect(Physics.default("steel"), PLAN, tmp_path)  # healed: read, no warning
    np.testing.assert_array_equal(again.pos, fresh.pos)
    assert path.is_file()


def test_a_cache_that_cannot_be_written_costs_only_the_caching(tmp_path, fresh, caplog):
    blocked = tmp_path / "a-file"
    blocked.write_text("x")  # the cache folder would have to be made inside a file
    with caplog.at_level(logging.WARNING, logger="controllers.dynamics"):
        got = load_or_collect(Physics.default("steel"), PLAN, blocked / "cache")
    np.testing.assert_array_equal(got.pos, fresh.pos)
    assert any("could not cache" in r.getMessage() for r in caplog.records)


def test_a_controller_learns_through_a_cut_short_cache(tmp_path, monkeypatch, caplog):
    """Every model-based controller reads this cache: a cut-short file no longer blocks them."""
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    make_controller("knn", n_commands=40)
    (path,) = tmp_path.glob("dynamics-*.npz")
    path.write_bytes(path.read_bytes()[:100])
    with caplog.at_level(logging.WARNING, logger="controllers.dynamics"):
        knn = make_controller("knn", n_commands=40)
    assert knn is not None and str(path) in caplog.text
    assert path.is_file() and list(tmp_path.glob("*.damaged-*"))
