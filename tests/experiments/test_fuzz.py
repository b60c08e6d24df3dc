"""Property tests of the parsers at the edge: random bad values never crash the entry points'
checks or pass them silently, and every refusal names its key or argument."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hydra.errors import HydraException
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf.errors import OmegaConfBaseException

import planners
from experiments import runner, training
from experiments.config import ConfigError
from maze import Maze

# Values as a user types them on the command line.
LITERALS = st.sampled_from([
    "abc", "null", "true", "false", "nan", "inf", "-inf", "0", "-1", "1", "2", "1.5", "-0.5",
    "1e9", "1e-9", "[1,2]", "[]", "{a: 1}", "''", "0x10", "3000", "'5'", "9999999999999",
])
VALUES = st.one_of(LITERALS, st.integers(-10**6, 10**6).map(str),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.text("abcxyz_-", min_size=1, max_size=6))

RUN_KEYS = {
    "episodes": lambda v: _int(v) and v >= 1,
    "seed": lambda v: _int(v) and v >= 0,
    "max_steps": lambda v: _int(v) and v >= 1,
    "goal_tolerance": lambda v: _num(v) and v > 0,
    "start_jitter": lambda v: _num(v) and v >= 0,
    "video_size": lambda v: _int(v) and 16 <= v <= 4096,
    "random_start_goal": lambda v: isinstance(v, bool),
    "video": lambda v: isinstance(v, bool),
    "progress": lambda v: isinstance(v, bool),
    "sim.max_tilt_deg": lambda v: _num(v) and 0 < v <= 10,
    "follow.radius": lambda v: _num(v) and v >= 0,
}
TRAIN_KEYS = {
    "seed": lambda v: v is None or (_int(v) and v >= 0),
    "num_threads": lambda v: v is None or (_int(v) and v >= 1),
    "final_eval_episodes": lambda v: _int(v) and v >= 0,
    "task.budget.n_epochs": lambda v: _int(v) and v >= 1,
    "task.budget.n_batches": lambda v: _int(v) and v >= 0,
    "task.action_repeat": lambda v: v is None or (_int(v) and v >= 1),
    "rl.agent.gamma": lambda v: _num(v) and 0 <= v < 1,
    "rl.agent.tau": lambda v: _num(v) and 0 < v <= 1,
    "rl.agent.noise_std": lambda v: _num(v) and v >= 0,
    "rl.schedule.batch_size": lambda v: _int(v) and v >= 1,
}


def _int(v) -> bool:
    return not isinstance(v, bool) and (isinstance(v, int) or (
        isinstance(v, float) and math.isfinite(v) and v.is_integer()))


def _num(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)


@pytest.fixture(scope="module")
def compose_cfg():
    """``compose_cfg(name, key, text)``: the ``name`` config with ``key=text`` applied as the
    command line applies it (Hydra's override parser, then the value set), or None when Hydra's
    parser itself refuses the text. The base configs are composed once for the module."""
    from pathlib import Path

    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    configs = Path(__file__).resolve().parents[2] / "configs"
    GlobalHydra.instance().clear()
    with initialize_config_dir(version_base="1.3", config_dir=str(configs)):
        base = {name: compose(config_name=name) for name in ("run", "train")}
    GlobalHydra.instance().clear()
    parser = OverridesParser.create()

    def make(name, key, text):
        try:
            value = parser.parse_override(f"{key}={text}").value()
        except (HydraException, OmegaConfBaseException) as err:
            assert key in str(err) or text in str(err), str(err)
            return None
        cfg = OmegaConf.create(OmegaConf.to_container(base[name]))
        try:
            OmegaConf.update(cfg, key, value, merge=False)
        except OmegaConfBaseException as err:  # e.g. a mapping where a number belongs
            assert key.split(".")[-1] in str(err), str(err)
            return None
        return cfg

    return make


@settings(max_examples=150)
@given(key=st.sampled_from(sorted(RUN_KEYS)), text=VALUES)
def test_run_options_are_accepted_only_when_valid(compose_cfg, key, text):
    cfg = compose_cfg("run", key, text)
    if cfg is None:
        return
    from omegaconf import OmegaConf

    value = OmegaConf.select(cfg, key)
    try:
        runner.check_config(cfg)
    except ConfigError as err:
        assert key in str(err) and "\n" not in str(err)
        assert not RUN_KEYS[key](value), f"{key}={value!r} is valid but was refused"
        return
    assert RUN_KEYS[key](value), f"{key}={value!r} passed the checks"


@settings(max_examples=150)
@given(key=st.sampled_from(sorted(TRAIN_KEYS)), text=VALUES)
def test_train_options_are_accepted_only_when_valid(compose_cfg, key, text):
    cfg = compose_cfg("train", key, text)
    if cfg is None:
        return
    from omegaconf import OmegaConf

    value = OmegaConf.select(cfg, key)
    try:
        training.check_config(cfg)
        training.train_config(cfg)
        kwargs = training.agent_kwargs(cfg.rl)
        training.buffer_kwargs(cfg.rl)
        from rl import DDPG

        DDPG(16, 2, 2, **{**kwargs, "hidden_sizes": (4,)})
    except ConfigError as err:
        assert key.split(".")[-1] in str(err) and "\n" not in str(err)
        assert not TRAIN_KEYS[key](value), f"{key}={value!r} is valid but was refused"
        return
    except ValueError as err:  # the agent's own range checks name the argument
        assert key.split(".")[-1] in str(err)
        assert not TRAIN_KEYS[key](value)
        return
    assert TRAIN_KEYS[key](value), f"{key}={value!r} passed the checks"


TINY = Maze.from_ascii("#######\n#S....#\n#.###.#\n#....G#\n#######\n")
ANY = st.one_of(st.none(), st.booleans(), st.integers(-1000, 1000),
                st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=4),
                st.lists(st.integers(), max_size=2))


@settings(max_examples=120)
@given(name=st.sampled_from(["convex", "prm", "rrt", "quadtree", "attraction"]),
       arg=st.sampled_from(["clearance", "hole_clearance", "seed", "res", "samples", "k",
                            "iterations", "step", "min_size", "blur", "top", "link_gateways",
                            "px_per_cell", "blur_cells"]),
       value=ANY)
def test_planner_arguments_build_a_valid_graph_or_are_named(name, arg, value):
    known = {"clearance", "hole_clearance", "seed", "res", *planners.params_of(name)}
    kwargs = {arg: value}
    try:
        g = planners.build(name, TINY, **kwargs)
    except (TypeError, ValueError) as err:
        assert arg in str(err) and "\n" not in str(err), str(err)
        return
    assert arg in known  # an unknown parameter is never ignored
    assert len(g.nodes) > 0 and np.isfinite(g.nodes).all()
    if arg in ("clearance", "hole_clearance", "res") and value is not None:
        assert isinstance(value, int | float) and math.isfinite(value) and value >= 0
    start, goal = TINY.cell_to_world(TINY.start), TINY.cell_to_world(TINY.goal)
    try:
        path = g.plan(start, goal)
    except planners.NoPath:
        return  # sampling planners may leave the pair unjoined with few samples
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert g.cspace.line_of_sight(path[:-1], path[1:]).all()


@pytest.mark.parametrize("n_pairs", [0, -1, 1.5, "10", None, True])
def test_evaluate_refuses_every_bad_pair_count(n_pairs):
    g = planners.build("convex", TINY)
    with pytest.raises(ValueError, match="n_pairs"):
        planners.evaluate(g, TINY, n_pairs=n_pairs)
