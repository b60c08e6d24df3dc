"""Perturbations of the physics (maze/perturb.py and its hooks in the board and the env)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from maze.actuator import CommandPath
from maze.board import Board
from maze.layout import Maze
from maze.perturb import KEYS, Perturbation, WarpField

G57 = 5.0 / 7.0 * 9.81  # rolling acceleration per radian of slope, m/s^2


def _rollout(steps: int = 150, seed: int = 3, **kwargs):
    env = gym.make("Labyrinth-v0", maze="classic", **kwargs)
    try:
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out, infos = [obs["observation"].copy()], []
        for _ in range(steps):
            obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
            out.append(obs["observation"].copy())
            infos.append((info["distance"], info["collisions"], info["is_success"]))
            if term or trunc:
                break
        return np.array(out), infos
    finally:
        env.close()


def test_absent_perturbation_is_bitwise_the_nominal_physics():
    plain, info = _rollout()
    for perturb in (None, {}, {"actuator_delay_s": None}):
        obs, inf = _rollout(perturb=perturb)
        assert np.array_equal(obs, plain) and inf == info


@pytest.mark.parametrize(("perturb", "names"), [
    ({"tilt_ofset_deg": (0.1, 0.0)}, ["tilt_ofset_deg", "tilt_offset_deg"]),
    ({"actuator_delay_s": -0.01}, ["actuator_delay_s", ">= 0"]),
    ({"friction_scale": float("nan")}, ["friction_scale", "finite"]),
    ({"ball_mass_scale": (1.2, 1.1)}, ["ball_mass_scale", "low <= high"]),
    ({"tilt_offset_deg": 0.5}, ["tilt_offset_deg", "(x, y)"]),
    ({"tilt_offset_deg": ((0.5, 0.0), (0.4, 0.0))}, ["tilt_offset_deg", "low <= high"]),
    ({"obs_delay_steps": 1.5}, ["obs_delay_steps", "whole number"]),
    ({"ball_radius_scale": 0.0}, ["ball_radius_scale", "> 0"]),
    ({"backlash_deg": "much"}, ["backlash_deg", "number"]),
    ([("actuator_delay_s", 0.1)], ["perturb must be a dict"]),
])
def test_bad_perturbations_are_refused_by_name(perturb, names):
    with pytest.raises(ValueError) as err:
        Perturbation.of(perturb)
    for name in names:
        assert name in str(err.value)


def test_ranges_are_drawn_per_episode_from_the_seed_and_pair_with_nominal_episodes():
    ranges = {"actuator_delay_s": (0.0, 0.04), "tilt_offset_deg": ((-0.5, -0.5), (0.5, 0.5)),
              "obs_delay_steps": (0, 3), "friction_scale": 2.0}
    env = gym.make("Labyrinth-v0", maze="classic", perturb=ranges)
    nominal = gym.make("Labyrinth-v0", maze="classic")
    try:
        drawn = []
        for seed in (0, 1, 0):
            obs, _ = env.reset(seed=seed)
            ref, _ = nominal.reset(seed=seed)
            assert np.array_equal(obs["desired_goal"], ref["desired_goal"])  # same start, goal
            v = env.unwrapped.perturbation
            assert 0.0 <= v.actuator_delay <= 0.04 and v.friction_scale == 2.0
            assert all(abs(t) <= math.radians(0.5) for t in v.tilt_offset)
            assert isinstance(v.obs_delay_steps, int) and 0 <= v.obs_delay_steps <= 3
            drawn.append(v)
        assert drawn[0] == drawn[2] and drawn[0] != drawn[1]
        env.reset()  # unseeded: a new draw, from the env's generator
        assert env.unwrapped.perturbation != drawn[0]
    finally:
        env.close()
        nominal.close()
    assert set(Perturbation.of({k: KEYS[k].nominal for k in KEYS}).as_dict()) == set(KEYS)


def _board(**kwargs) -> Board:
    return Board(Maze.named("open"), **kwargs)


def _rest(board: Board, steps: int, xy=(0.0, 0.0)) -> np.ndarray:
    board.reset(np.asarray(xy, float))
    out = []
    for _ in range(steps):
        board.step()
        out.append(board.ball_position())
    return np.array(out)


def test_a_tilt_offset_makes_a_resting_ball_roll_the_right_way():
    board = _board()
    try:
        p = Perturbation.of({"tilt_offset_deg": (0.5, -0.25)}).sample(np.random.default_rng(0))
        board.set_perturbation(p)
        path = _rest(board, 50)
        assert np.allclose(board.tilt(), 0.0, atol=1e-6)  # the board reports a level plate
        d = path[-1] - path[0]
        assert d[0] > 0 > d[1]
        t = 0.49  # from the second position on
        acc = 2 * (path[-1] - path[0]) / t**2
        assert acc == pytest.approx(G57 * np.radians([0.5, -0.25]), rel=0.15)
        board.set_perturbation(None)  # back to nominal: the ball stays
        path = _rest(board, 50)
        assert np.abs(path[-1] - path[0]).max() < 1e-5
    finally:
        board.close()


def test_a_delay_shifts_the_tilt_response_by_that_many_steps():
    def response(delay: float) -> np.ndarray:
        board = _board()
        try:
            if delay:
                board.set_perturbation(Perturbation.of({"actuator_delay_s": delay}).sample(
                    np.random.default_rng(0)))
            board.reset(np.zeros(2))
            board.set_command((math.radians(3.0), 0.0))
            out = []
            for _ in range(30):
                board.step()
                out.append(board.tilt()[0])
            return np.array(out)
        finally:
            board.close()

    nominal, late = response(0.0), response(0.04)
    assert np.all(late[:4] == 0.0) and nominal[0] > 0
    assert np.abs(late[4:] - nominal[:-4]).max() < 2e-4


def test_backlash_is_a_dead_band_on_reversal():
    b = math.radians(0.2)
    path = CommandPath(0.01, backlash=b)
    path.reset((0.0, 0.0))
    up = path((math.radians(1.0), 0.0))[0]
    assert up == pytest.approx(math.radians(1.0) - b / 2)  # short by half the band
    back = path((math.radians(1.0) - 0.8 * b, 0.0))[0]
    assert back == up  # a reversal inside the band does not move the plate
    back = path((math.radians(1.0) - 1.5 * b, 0.0))[0]
    assert back == pytest.approx(up - 0.5 * b)
    board = _board()  # and the plate itself
    try:
        board.set_perturbation(Perturbation.of({"backlash_deg": 0.2}).sample(
            np.random.default_rng(0)))
        board.reset(np.zeros(2))
        tilts = []
        for cmd in (1.0, 1.0 - 0.16, 1.0 - 0.3):
            board.set_command((math.radians(cmd), 0.0))
            for _ in range(30):
                board.step()
            tilts.append(math.degrees(board.tilt()[0]))
        assert tilts[0] == pytest.approx(0.9, abs=0.01)
        assert tilts[1] == pytest.approx(tilts[0], abs=0.01)
        assert tilts[2] == pytest.approx(0.8, abs=0.01)
    finally:
        board.close()


def test_a_warped_plate_makes_a_resting_ball_drift_on_a_level_board():
    field = WarpField((0.3, 0.3), 0.0003, 0)
    assert field.height(np.array([[0.0, 0.0]])).shape == (1,)
    pts = np.stack(np.meshgrid(np.linspace(-0.15, 0.15, 61), np.linspace(-0.15, 0.15, 61)),
                   -1).reshape(-1, 2)
    assert field.height(pts).max() == pytest.approx(0.0003, rel=0.02)
    board = _board()
    try:
        values = Perturbation.of({"plate_warp_mm": 0.3, "warp_seed": 0}).sample(
            np.random.default_rng(0))
        board.set_perturbation(values)
        warp = WarpField(board.geometry.size, 0.0003, 0)
        g = warp.gradient(pts)
        inside = np.all(np.abs(pts) < np.asarray(board.geometry.half) - 0.03, axis=1)
        start = pts[inside][np.argmax(np.hypot(*g[inside].T))]  # the steepest place
        path = _rest(board, 60, start)
        assert board.ball_height() == pytest.approx(board.true_ball.radius + board.surface_height(
            path[-1]), abs=5e-5)
        moved = path[-1] - start
        down = -warp.gradient(start)
        assert np.hypot(*moved) > 5e-4
        assert moved @ down / (np.hypot(*moved) * np.hypot(*down)) > 0.95  # downhill
    finally:
        board.close()


def test_scales_change_what_they_scale():
    board = _board()
    try:
        nominal = board.true_ball
        v = Perturbation.of({"ball_radius_scale": 1.04, "ball_mass_scale": 1.5,
                             "friction_scale": 4.0, "restitution_scale": 2.0}).sample(
            np.random.default_rng(0))
        board.set_perturbation(v)
        board.reset(np.zeros(2))
        for _ in range(5):
            board.step()
        assert board.ball_height() == pytest.approx(1.04 * nominal.radius, abs=2e-5)
        info = board.client.getDynamicsInfo(board.ball_id, -1)
        assert info[0] == pytest.approx(1.5 * nominal.mass)
        assert info[5] == pytest.approx(2.0 * nominal.restitution)
        assert info[6] == pytest.approx(4.0 * nominal.rolling_friction)
        assert board.ball == nominal  # what a controller is told stays the nominal ball
    finally:
        board.close()


def test_restitution_and_rolling_friction_are_measured_on_the_ball():
    def run(perturb) -> tuple[float, float]:
        board = Board(Maze.named("open"))
        try:
            if perturb:
                board.set_perturbation(Perturbation.of(perturb).sample(np.random.default_rng(0)))
            hw = board.geometry.half[0] - board.maze.cell_size  # the inner wall's face
            board.reset(np.array([hw - 0.03, 0.0]))
            c = board.client
            c.resetBaseVelocity(board.ball_id, [0.3, 0, 0], [0, 0.3 / board.true_ball.radius, 0])
            board._read_state()
            vx = []
            for _ in range(40):
                board.step()
                vx.append(board.ball_velocity()[0])
            vx = np.array(vx)
            rebound = -vx.min()
            return rebound / vx[0], vx[0] - vx[5]
        finally:
            board.close()

    e0, slow0 = run(None)
    e1, _ = run({"restitution_scale": 2.0})
    _, slow2 = run({"friction_scale": 8.0})
    assert e1 > 1.3 * e0
    assert slow2 > 3 * slow0 > 0


def test_a_rate_scale_slows_the_tilt():
    def peak_rate(scale):
        board = _board()
        try:
            if scale != 1.0:
                board.set_perturbation(Perturbation.of({"tilt_rate_scale": scale}).sample(
                    np.random.default_rng(0)))
            board.reset(np.zeros(2))
            board.set_command((math.radians(8.0), 0.0))
            rates = []
            for _ in range(20):
                board.step()
                rates.append(board.tilt_velocity()[0])
            return max(rates)
        finally:
            board.close()

    assert peak_rate(0.5) == pytest.approx(0.5 * peak_rate(1.0), rel=0.05)


def test_observation_delay_and_noise_change_only_what_the_controller_sees():
    plain, info = _rollout(steps=80)
    late, info_late = _rollout(steps=80, perturb={"obs_delay_steps": 3})
    assert info_late == info  # the physics and the truth are the same
    assert np.array_equal(late[3:, :16], plain[:-3, :16])  # the observation is 3 steps old
    noisy, info_noisy = _rollout(steps=80, perturb={"obs_noise_m": 0.0005})
    assert info_noisy == info
    err = noisy[:, :8] - plain[:, :8]
    assert 0.0003 < err.std() < 0.0007
    assert np.array_equal(noisy[:, 8:16], plain[:, 8:16])  # tilts are not noisy
    assert np.array_equal(noisy[1:, 0:6], noisy[:-1, 2:8])  # a frame keeps its noise


def test_a_step_change_in_the_middle_of_an_episode():
    env = gym.make("Labyrinth-v0", maze="open")
    try:
        env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.05, 0.05)})
        for _ in range(20):
            obs, *_ = env.step(np.zeros(2))
        assert np.abs(obs["achieved_goal"]).max() < 1e-4
        env.unwrapped.perturb_now({"tilt_offset_deg": (0.0, 1.0)})
        for _ in range(40):
            obs, *_ = env.step(np.zeros(2))
        assert obs["achieved_goal"][1] > 1e-3
        with pytest.raises(ValueError, match="obs_delay_steps"):
            env.unwrapped.perturb_now({"obs_delay_steps": 2})
        env.reset(seed=0)  # the change ends with its episode
        assert env.unwrapped.perturbation is None
    finally:
        env.close()
