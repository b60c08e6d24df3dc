"""The constrained MPC on the real board: tracking, limits, walls, holes, fallback."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from controllers.base import Physics
from controllers.cmpc import ConstrainedMpcController, Reference, straight_reference
from maze import Maze

R = 0.00635


def _run(env, ctl, goal, steps=400, reference_fn=None, env_goal=None):
    obs, info = env.reset(seed=0, options={"goal": goal if env_goal is None else env_goal,
                                           **env.unwrapped._opts})
    ctl.reset(obs)
    xs, actions = [], []
    env.unwrapped._hit_speeds = []
    for _ in range(steps):
        ref = reference_fn(obs) if reference_fn is not None else None
        a = ctl.act(obs, goal, reference=ref)
        actions.append(a)
        obs, _, term, trunc, info = env.step(a)
        xs.append(obs["achieved_goal"].astype(float))
        if info["collisions_step"]:
            env.unwrapped._hit_speeds.append(info["speed"])
        if term or trunc:
            break
    return np.array(xs), np.array(actions), info


@pytest.fixture(scope="module")
def open_env():
    env = gym.make("Labyrinth-v0", maze="open", max_episode_steps=800)
    yield env
    env.close()


@pytest.fixture(scope="module")
def ctl(open_env):
    return ConstrainedMpcController(Physics.of_env(open_env),
                                    geometry=open_env.unwrapped.maze.geometry)


def test_reaches_a_target_and_stops_slowly(open_env, ctl):
    open_env.unwrapped._opts = {"start": (-0.08, -0.05)}
    xs, actions, info = _run(open_env, ctl, (0.07, 0.06))
    assert info["is_success"]
    assert info["speed"] <= 0.02  # the straight reference creeps into the goal
    assert np.abs(actions).max() <= 1.0 + 1e-6


def test_commands_respect_the_tilt_and_rate_limits(open_env, ctl):
    open_env.unwrapped._opts = {"start": (0.08, 0.08)}
    ctl.solve_times.clear()
    xs, actions, info = _run(open_env, ctl, (-0.09, -0.09), steps=150)
    tilt = actions.astype(float) * ctl.max_tilt
    assert np.abs(tilt).max() <= ctl.u_max + 1e-9
    step = np.abs(np.diff(tilt, axis=0))
    # The rate limit shrinks away from the axes; it is never above the joints' limit.
    assert step.max() <= ctl.rate_max * ctl.dt + 1e-6
    stats = ctl.solve_time_stats
    assert stats["solves"] >= len(actions)


def test_a_reference_into_a_wall_stops_short_of_it(open_env, ctl):
    """The reference runs on into the frame at 0.3 m/s; the ball stops at its radius."""
    env = open_env
    env.unwrapped._opts = {"start": (0.0, 0.0)}
    inner = env.unwrapped.maze.size_m[0] / 2 - env.unwrapped.maze.cell_size  # open: 1-cell rim
    target = np.array([inner + 0.05, 0.0])  # beyond the wall

    def ref(obs):
        p = obs["achieved_goal"].astype(float)
        h = ctl.h
        pos = p + np.outer(np.arange(1, h + 1) * 0.3 * ctl.dt, (1.0, 0.0))
        return Reference(pos, np.tile((0.3, 0.0), (h, 1)))

    xs, _, info = _run(env, ctl, target, steps=250, reference_fn=ref, env_goal=(0.0, 0.1))
    g = env.unwrapped.maze.geometry
    assert (g.wall_distance(xs) >= R - 5e-4).all()
    assert xs[:, 0].max() > inner - R - 0.01  # it did go all the way to the wall
    # It braked from 0.3 m/s in time: whatever touches follow, none is a hit at speed.
    assert max(env.unwrapped._hit_speeds, default=0.0) < 0.03


def test_keeps_off_a_hole_the_reference_crosses():
    m = Maze.from_geometry((0.2, 0.12), [], [(0.0, 0.0, 0.0072)], name="one-hole")
    env = gym.make("Labyrinth-v0", maze=m, max_episode_steps=600)
    c = ConstrainedMpcController(Physics.of_env(env), geometry=m.geometry)
    start, goal = np.array([-0.07, 0.003]), np.array([0.07, 0.003])  # 3 mm off the hole's middle
    env.unwrapped._opts = {"start": start}

    def ref(obs):
        p = obs["achieved_goal"].astype(float)
        return straight_reference(p, goal, 0.0, 0.2, 0.4, c.dt, c.h)

    xs, _, info = _run(env, c, goal, steps=500, reference_fn=ref)
    assert not info["hole"]
    assert info["is_success"]
    d = np.hypot(xs[:, 0], xs[:, 1])
    assert d.min() >= 0.0072  # the centre never went over the disc
    env.close()


def test_a_failed_solve_falls_back_and_is_counted(open_env):
    c = ConstrainedMpcController(Physics.of_env(open_env), max_speed=0.3,
                                 geometry=open_env.unwrapped.maze.geometry, iter_limit=1)
    open_env.unwrapped._opts = {"start": (-0.05, 0.0)}
    xs, actions, info = _run(open_env, c, (0.05, 0.0), steps=60)
    assert c.fallbacks > 0
    assert np.isfinite(actions).all() and np.abs(actions).max() <= 1.0 + 1e-6
    assert xs[-1, 0] > -0.05  # the fallback still heads for the target


def test_bad_references_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        Reference(np.full((3, 2), np.nan), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"\(H, 2\)"):
        Reference(np.zeros((3, 2)), np.zeros((4, 2)))


def test_missing_solver_names_the_package(monkeypatch):
    import controllers.cmpc as cmpc

    monkeypatch.setattr(cmpc, "daqp", None)
    with pytest.raises(ImportError, match=r"pip install daqp .*\[mpc\]"):
        cmpc.ConstrainedMpcController(Physics.default())


def test_straight_reference_brakes_to_rest():
    ref = straight_reference((0, 0), (0.1, 0), 0.0, 0.5, 1.0, 0.01, 200)
    v = np.hypot(*ref.vel.T)
    assert v.max() <= 0.5 + 1e-9
    assert np.allclose(ref.pos[-1], (0.1, 0.0))
    assert v[-1] == 0.0
    # Never faster than it could still stop: v^2 <= 2 a (L - s); slow near the goal.
    s = ref.pos[:, 0]
    assert (v**2 <= 2 * 1.0 * (0.1 - s) + 1e-9).all()
    assert (v[0.1 - s < 0.015] <= 0.012 + 1e-12).all()
    assert math.isclose(float(ref.pos[0, 0]), 0.01 * 0.01 * 1.0, rel_tol=0.01)
