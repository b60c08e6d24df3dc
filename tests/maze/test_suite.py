"""The generalisation suite: families, names, seeds, sizes, soundness, and the env on it."""

import hashlib
import random

import gymnasium as gym
import numpy as np
import pytest
from scipy import ndimage

import maze  # noqa: F401  (registers the env ids)
from maze import LayoutError, suite
from maze.suite import BALL_DIAMETER, BALL_RADIUS


@pytest.fixture(scope="module")
def everything():
    return suite.layouts(None)


def _fingerprint(m) -> str:
    """A digest of everything that makes a layout: grid, marks, and a board's geometry."""
    h = hashlib.sha256()
    h.update(m.name.encode())
    h.update(np.ascontiguousarray(m.walls).tobytes())
    h.update(np.ascontiguousarray(m.holes).tobytes())
    h.update(repr((m.start, m.goal, m.cell_size, sorted(m.meta.items()))).encode())
    if m.is_board:
        g = m.geometry
        for field in ("walls", "holes", "course"):
            h.update(np.ascontiguousarray(g[field]).tobytes())
        h.update(np.asarray([m.start_xy, m.goal_xy]).tobytes())
    return h.hexdigest()


def test_families_and_their_descriptions():
    assert suite.families() == ["boards", "cells", "hard", "mazes", "rooms"]
    text = suite.describe()
    assert list(text) == suite.families()
    assert all(isinstance(t, str) and len(t) > 20 for t in text.values())


def test_every_family_is_non_empty_with_unique_names(everything):
    names = [m.name for m in everything]
    assert len(names) == len(set(names))
    assert names == suite.names()
    for family in suite.families():
        mine = suite.layouts(family)
        assert len(mine) >= 8
        for m in mine:
            assert m.name.startswith(f"{family}/")
            assert m.meta["family"] == family and m.meta["suite"] == suite.VERSION
            assert {"kind", "seed", "cell_size", "corridor_d", "holdout"} <= set(m.meta)
            assert m.start_xy is not None and m.goal_xy is not None
    assert sum(len(suite.layouts(f)) for f in suite.families()) == len(everything)


def test_layouts_are_deterministic_and_need_no_global_seed(everything):
    before = [_fingerprint(m) for m in everything]
    suite.clear_cache()
    np.random.seed(12345)  # global generators must not matter
    random.seed(12345)
    np.random.random(10)
    again = [_fingerprint(m) for m in suite.layouts(None)]
    assert again == before
    assert [_fingerprint(m) for m in suite.layouts(None)] == before  # cached: the same again


def test_one_layout_by_name_and_bad_names(everything):
    m = suite.layout("cells/backtracker-c5mm-w2.0d")
    assert m is suite.layout("cells/backtracker-c5mm-w2.0d")
    assert m.cell_size == pytest.approx(0.005)
    assert m.meta["corridor_d"] == pytest.approx(25 / 12.7, abs=1e-3)
    with pytest.raises(LayoutError, match="no suite layout 'cells/nope'; known: cells/"):
        suite.layout("cells/nope")
    with pytest.raises(LayoutError, match="known: boards, cells, hard, mazes, rooms"):
        suite.layout("nope/x")
    with pytest.raises(ValueError, match="unknown suite family 'grids'"):
        suite.layouts("grids")


def test_quick_subsets_are_small_parts_of_each_family():
    for family in suite.families():
        quick = suite.names(family, quick=True)
        assert 2 <= len(quick) <= 3
        assert set(quick) <= set(suite.names(family))
    assert len(suite.layouts(None, quick=True)) == sum(
        len(suite.names(f, quick=True)) for f in suite.families())


def test_start_and_goal_share_a_free_region_everywhere(everything):
    unreachable = [m.name for m in everything if not suite.same_region(m)]
    assert unreachable == []


def test_same_region_sees_a_split_board():
    from maze import Maze

    split = Maze.from_geometry((0.2, 0.1), [(-0.005, -0.05, 0.005, 0.05)], (), (-0.05, 0.0),
                               (0.05, 0.0))
    assert not suite.same_region(split)
    narrow = Maze.from_geometry((0.2, 0.1), [(-0.005, -0.05, 0.005, 0.037)], (), (-0.05, 0.0),
                                (0.05, 0.0))  # a 13 mm gap: the ball passes with 0.3 mm
    assert suite.same_region(narrow)


def _wall_thickness_cells(walls: np.ndarray, k: int) -> bool:
    padded = np.pad(walls, k, constant_values=True)
    opened = ndimage.binary_opening(padded, structure=np.ones((k, k), bool))
    return bool(np.array_equal(opened[k:-k, k:-k], walls))


def test_cells_span_resolutions_and_corridor_widths():
    cells = suite.layouts("cells")
    assert {round(m.cell_size * 1000) for m in cells} == {1, 2, 5, 10, 20}
    assert {m.meta["target_d"] for m in cells} == {1.2, 1.5, 2.0, 3.0, 4.0}
    assert {m.meta["kind"] for m in cells} >= {"backtracker", "braid"}
    for m in cells:
        real, target = m.meta["corridor_d"], m.meta["target_d"]
        assert abs(real / target - 1) <= 0.15 + 1e-9 and real >= 1.1
        # walls at least 4 mm, measured on the grid: every wall cell sits in a k x k wall block
        k = int(round(m.meta["wall_m"] / m.cell_size))
        assert k * m.cell_size >= 0.004 - 1e-12
        assert _wall_thickness_cells(m.walls, k)
        assert max(m.size_m) <= 0.4 + 1e-9
        # the corridor really is that wide: the free square between the outer walls and the
        # first pillar of the lattice, and no cell more
        w = round(real * BALL_DIAMETER / m.cell_size)
        assert w * m.cell_size == pytest.approx(real * BALL_DIAMETER, abs=1e-6)
        assert m.free[k:k + w, k:k + w].all()
        assert m.walls[k + w:k + w + k, k + w:k + w + k].all()
        assert m.walls[:k].all() and m.walls[:, :k].all()
    # the same maze at every resolution: one lattice per kind, drawn at every cell size
    by_kind = {}
    for m in cells:
        by_kind.setdefault(m.meta["kind"], set()).add((m.meta["seed"], m.meta["lattice"]))
    assert all(len(v) == 1 for v in by_kind.values())


def test_mazes_reach_100_by_100_and_fit_the_ball():
    mazes = suite.layouts("mazes")
    shapes = {m.shape for m in mazes}
    assert min(shapes) == (15, 15) and max(shapes) == (100, 100)
    assert {m.meta["kind"] for m in mazes} == {"backtracker", "braid", "rooms"}
    for m in mazes:
        assert m.cell_size >= 0.004  # one-cell walls of 2 cm
        assert m.meta["corridor_d"] * BALL_DIAMETER >= 1.1 * BALL_DIAMETER
        labels, n = ndimage.label(m.free)
        assert n == 1 and labels[m.start] == labels[m.goal]


def test_rooms_vary_in_size_and_door_width():
    rooms = suite.layouts("rooms")
    doors = {m.meta["target_d"] for m in rooms}
    assert min(doors) == 1.2 and max(doors) == 3.0 and len(doors) >= 3
    assert len({m.shape for m in rooms}) >= 6
    for m in rooms:
        assert 1.1 <= m.meta["corridor_d"] <= 3.3
        assert m.meta["wall_m"] >= 0.004
        assert m.meta["kind"] == "rooms"


def test_boards_are_real_size_sound_and_full_of_holes():
    boards = suite.layouts("boards")
    names = [m.name for m in boards]
    assert "boards/wooden" in names and "boards/wooden_easy" in names
    assert sum(m.meta["kind"] == "generated" for m in boards) >= 4
    for m in boards:
        g = m.geometry
        assert m.is_board and all(0.2 - 1e-9 <= s <= 0.3 + 1e-9 for s in g.size)
        assert m.meta["cell_size"] is None
        assert g.course is not None and len(g.course) >= 8
        assert suite.board_problems(m) == [], m.name
        if m.name != "boards/wooden_easy":  # the stepping stone has fewer
            assert 20 <= len(g.holes) <= 60, m.name
        assert ((g.holes[:, 2] >= 0.007 - 1e-12) & (g.holes[:, 2] <= 0.0075 + 1e-12)).all()
        t = np.minimum(g.walls[:, 2] - g.walls[:, 0], g.walls[:, 3] - g.walls[:, 1])
        assert t.min() >= 0.004 - 1e-9 and t.max() <= 0.005 + 1e-9
        assert m.meta["corridor_d"] * BALL_DIAMETER >= 2 * (BALL_RADIUS + 1e-4) - 1e-9


@pytest.mark.parametrize("name", suite.names(None, quick=True))
def test_env_builds_and_resets_on_the_quick_subset(name):
    m = suite.layout(name)
    env = gym.make("Labyrinth-v0", maze=m)
    try:
        obs, info = env.reset(seed=0)
        g = m.geometry
        ball = obs["achieved_goal"].astype(float)
        assert g.fits(ball, BALL_RADIUS - 1e-4)
        assert np.hypot(*(ball - suite.placed(m, m.start_xy))) < 3e-3
        assert np.hypot(*(obs["desired_goal"] - suite.placed(m, m.goal_xy))) < 3e-3
        for _ in range(10):
            obs, reward, terminated, truncated, info = env.step(np.array([0.3, -0.3]))
        assert not info["fell"]
    finally:
        env.close()


def test_built_in_boards_keep_their_plan_margins():
    # the suite's copy of a board must plan with the board's own margins, or passages that the
    # real board leaves open close (the wooden board's 13.3 mm passages with a 12.7 mm ball)
    from maze import Maze

    for name in suite.BOARD_BUILTINS:
        m = suite.layout(f"boards/{name}")
        ref = Maze.named(name)
        assert (m.margin, m.hole_margin) == (ref.margin, ref.hole_margin)
        assert m.meta["family"] == "boards"


def test_hard_family_and_its_holdout_split():
    hard = suite.layouts("hard")
    assert len([m for m in hard if m.meta["kind"] == "generated"]) >= 8
    assert "hard/wooden_hard" in [m.name for m in hard]
    held = suite.layouts("hard", holdout=True)
    tune = suite.layouts("hard", holdout=False)
    assert [m.meta["seed"] for m in held] == list(suite.HARD_HOLDOUT) and len(held) == 3
    assert all(m.meta["holdout"] for m in held) and not any(m.meta["holdout"] for m in tune)
    assert sorted(m.name for m in held + tune) == sorted(m.name for m in hard)
    # only the hard family holds anything out
    assert suite.names(None, holdout=True) == [m.name for m in held]
    assert set(suite.names("hard", quick=True)) <= {m.name for m in tune}
    for m in hard:
        assert m.meta["holes"] == len(m.geometry.holes)
        assert m.meta["course_m"] == pytest.approx(suite.course_length(m.course), abs=1e-4)


def test_measure_table_and_pictures_of_the_boards(tmp_path, capsys):
    names = ["wooden_hard", "hard/gen-s1-276x231mm"]
    rows = suite.measure_rows(names)
    assert [r[0] for r in rows] == names
    for r in rows:
        f = suite.board_figures(suite._board(r[0]))
        assert r[3] == str(f["holes"]) and r[4] == str(f["holes_near_turns"])
        assert r[6].startswith(f"{f['tight_passages']}: ")
    table = suite.measure_table(names)
    assert table.count("\n") == 3 and table.startswith("| board |")
    files = suite.write_pictures(tmp_path / "pics", names[1:])
    assert [f.name for f in files] == ["hard_gen-s1-276x231mm.png"]
    assert sorted(p.name for p in (tmp_path / "pics").iterdir()) == sorted(f.name for f in files)
    assert suite.main(["--figures", "hard/gen-s1-276x231mm"]) == 0
    assert "holes_near_turns" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        suite.main(["--figures", "hard/nope"])
