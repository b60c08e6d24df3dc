"""The certified line of sight (planners/sight.py): conservative, and what the shortcut uses."""

import numpy as np
import pytest

import planners
from maze import Maze
from planners.evaluate import sample_pairs
from planners.sight import Sight


@pytest.fixture(scope="module")
def wooden():
    return planners.build("convex", Maze.named("wooden"), seed=0)


def test_certified_means_exactly_clear(wooden):
    cs = wooden.cspace
    sight = Sight(cs)
    rng = np.random.default_rng(0)
    a = cs.sample(rng, 4000)
    b = a + rng.normal(0.0, 0.02, a.shape)  # mostly short segments, many of them clear
    b = b[cs.geometry.contains(b)][:3000]
    a = a[:len(b)]
    sure, exact = sight.certify(a, b), cs.line_of_sight(a, b)
    assert not (sure & ~exact).any()  # never "clear" where the exact engine says no
    assert sure.sum() >= 0.8 * exact.sum()  # and it certifies most of what is clear
    # a segment lying on a cell edge, one through a cell corner, a point, and off the raster
    rc = np.argwhere(sight.cells)[len(sight.cells.nonzero()[0]) // 2]
    corner = sight.world(rc.astype(float))
    along = sight.world(rc + np.array([0.0, 0.5]))
    assert sight.certify(corner, corner)[0] == bool(sight.cells[rc[0], rc[1]])
    for p, q in ((corner, along), (corner, corner + 3 * cs.res * np.array([1.0, 1.0]))):
        assert not sight.certify(p, q)[0] or cs.line_of_sight(p, q)
    far = np.array([1.0, 1.0])
    assert not sight.certify(corner, far)[0]


def test_shortcut_paths_are_exact_tight_and_never_longer(wooden):
    cs = wooden.cspace
    starts, goals = sample_pairs(cs, 25, np.random.default_rng(3))
    for k, (s, g) in enumerate(zip(starts, goals, strict=True)):
        raw = wooden.plan(s, g)
        fast = wooden.plan(s, g, shortcut=True)
        assert cs.line_of_sight(fast[:-1], fast[1:]).all()
        np.testing.assert_array_equal(fast[[0, -1]], raw[[0, -1]])

        def length(p):
            return float(np.hypot(*np.diff(p, axis=0).T).sum())

        assert length(fast) <= length(raw) + 1e-12
        if k >= 5:  # the exact engine's shortcut takes a few hundred ms: compare on five
            continue
        exact = wooden.shortcut(raw, exact=True)
        assert cs.line_of_sight(exact[:-1], exact[1:]).all()
        assert length(fast) <= 1.03 * length(exact)  # about a pixel off the zones, no more
    assert wooden.stats.get("exact_shortcuts", 0) == 0
