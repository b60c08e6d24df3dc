"""Perturbations from the config tree: configs/sim/perturb and experiments.run's env."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException

from experiments.runner import build_env
from maze import Maze
from maze.perturb import KEYS

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def test_every_sim_preset_lists_every_perturbation_as_nominal(compose_cfg):
    for preset in sorted(p.stem for p in (CONFIGS / "sim").glob("*.yaml")):
        cfg = compose_cfg("run", [f"sim={preset}"])
        assert set(cfg.sim.perturb) == set(KEYS)
        assert all(v is None for v in cfg.sim.perturb.values())
        env = build_env(cfg, Maze.named("open"))
        assert env.unwrapped.perturb is None  # nominal: bitwise the env without perturb
        env.close()


def test_command_line_values_and_ranges_reach_the_env(compose_cfg):
    cfg = compose_cfg("run", ["sim.perturb.actuator_delay_s=0.04",
                              "sim.perturb.tilt_offset_deg=[0.5,0]",
                              "sim.perturb.obs_delay_steps=[0,2]"])
    env = build_env(cfg, Maze.named("open"))
    try:
        env.reset(seed=0)
        v = env.unwrapped.perturbation
        assert v.actuator_delay == 0.04 and v.tilt_offset == (math.radians(0.5), 0.0)
        assert v.obs_delay_steps in (0, 1, 2)
    finally:
        env.close()


def test_the_randomised_preset_draws_every_key(compose_cfg):
    cfg = compose_cfg("run", ["sim/perturb=randomised"])
    env = build_env(cfg, Maze.named("open"))
    try:
        assert env.unwrapped.perturb.randomised
        assert set(env.unwrapped.perturb.entries) == set(KEYS)
    finally:
        env.close()


def test_a_bad_perturbation_on_the_command_line_is_named(compose_cfg):
    with pytest.raises(ConfigCompositionException):  # an unknown key is not in the tree
        compose_cfg("run", ["sim.perturb.tilt_ofset_deg=1"])
    cfg = compose_cfg("run", ["sim.perturb.backlash_deg=-0.1"])
    with pytest.raises(ValueError, match="backlash_deg"):
        build_env(cfg, Maze.named("open"))
