"""Property tests of the world's parsers and constructors: layout text, board files, arrays,
env arguments. Random input either builds a valid maze (whose invariants hold) or is refused with
a LayoutError / ValueError -- never another exception, never a silently wrong maze."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import maze  # noqa: F401  (registers the env ids)
from maze import LayoutError, Maze

NUMBERS = st.one_of(st.floats(-0.3, 0.3), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(-5, 5), st.sampled_from(["a", None, True, [], "0.1"]))


def _valid_board(m: Maze) -> None:
    """The invariants a built board keeps."""
    g = m.geometry
    hw, hh = g.half
    assert hw > 0 and hh > 0
    assert np.isfinite(g.walls).all() and np.isfinite(g.holes).all()
    if len(g.walls):
        assert (g.walls[:, 2] > g.walls[:, 0]).all() and (g.walls[:, 3] > g.walls[:, 1]).all()
        assert (np.abs(g.walls[:, [0, 2]]) <= hw + 1e-9).all()
        assert (np.abs(g.walls[:, [1, 3]]) <= hh + 1e-9).all()
    if len(g.holes):
        assert (g.holes[:, 2] > 0).all()
        assert (g.wall_distance(g.holes[:, :2], edge=False) >= g.holes[:, 2] - 1e-9).all()
    for p in (m.start_xy, m.goal_xy):
        if p is not None:
            assert g.fits(p, 0.00635 - 1e-9)


@settings(max_examples=150)
@given(st.text(alphabet="#.SGO \n:;x1", max_size=80))
def test_layout_text_builds_or_is_refused(text):
    try:
        m = Maze.from_ascii(text)
    except LayoutError:
        return
    assert m.walls.shape == m.holes.shape and m.free.any()
    assert not (m.walls & m.holes).any()


@settings(max_examples=120)
@given(st.lists(st.lists(st.sampled_from([0, 1, 2, True, False, None, 0.5, "x"]),
                         min_size=0, max_size=5), min_size=0, max_size=5),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.001, 0.02])))
def test_arrays_build_or_are_refused(rows, cell):
    try:
        m = Maze.from_array(rows, cell_size=cell)
    except LayoutError:
        return
    assert math.isfinite(m.cell_size) and m.cell_size > 0
    assert m.walls.dtype == bool and m.free.any()


BOARD = st.fixed_dictionaries(
    {"size": st.one_of(st.lists(NUMBERS, min_size=0, max_size=3),
                       st.just([0.2, 0.12]), NUMBERS)},
    optional={
        "walls": st.lists(st.lists(NUMBERS, min_size=3, max_size=5), max_size=4),
        "holes": st.lists(st.lists(NUMBERS, min_size=2, max_size=4), max_size=4),
        "start": st.lists(NUMBERS, min_size=1, max_size=3),
        "goal": st.lists(NUMBERS, min_size=2, max_size=2),
        "course": st.lists(st.lists(NUMBERS, min_size=2, max_size=2), max_size=4),
        "units": st.sampled_from(["m", "mm", "inch", 3]),
        "name": st.one_of(st.text(max_size=5), st.integers(), st.lists(st.integers())),
        "colour": st.just("red"),
    })


@settings(max_examples=200)
@given(BOARD)
def test_board_files_build_or_are_refused_with_a_located_error(fields):
    text = yaml.safe_dump(fields)
    try:
        m = Maze.from_yaml(text, source="fuzz.yaml")
    except LayoutError as exc:
        assert str(exc).startswith("fuzz.yaml")  # every refusal names the file
        return
    _valid_board(m)


@settings(max_examples=40)
@given(st.text(max_size=60))
def test_any_text_as_a_board_file_builds_or_is_refused(text):
    try:
        m = Maze.from_yaml(text, source="fuzz.yaml")
    except LayoutError as exc:
        assert "fuzz.yaml" in str(exc)
        return
    _valid_board(m)


ENV_ARGS = st.fixed_dictionaries({}, optional={
    "goal_tolerance": NUMBERS, "collision_penalty": NUMBERS, "success_speed": NUMBERS,
    "max_tilt_deg": NUMBERS, "max_steps": NUMBERS, "map_cell": NUMBERS,
    "include_map": st.sampled_from([True, False, 1, "yes"]),
    "render_size": st.sampled_from([(64, 64), (-5, 10), (0, 0), 64, (1e9, 2), ("a", 2)]),
})


@settings(max_examples=60)
@given(ENV_ARGS)
def test_env_arguments_build_a_working_env_or_are_refused(kwargs):
    try:
        env = gym.make("Labyrinth-v0", maze="open", **kwargs)
    except (ValueError, TypeError) as exc:
        assert any(k in str(exc) for k in kwargs), exc  # the refusal names the argument
        return
    try:
        obs, _ = env.reset(seed=0)
        for _ in range(3):
            obs, reward, *_ = env.step(np.array([0.5, -0.5], np.float32))
            assert np.isfinite(reward)
            assert np.isfinite(obs["observation"]).all()
    finally:
        env.close()
