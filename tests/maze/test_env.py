"""The Gymnasium goal envs on the real PyBullet board."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import maze  # noqa: F401  (registers the ids)
from maze import LayoutError, Maze
from maze.env import HISTORY


@pytest.fixture
def open_env():
    env = gym.make("Labyrinth-v0", maze="open")
    yield env
    env.close()


@pytest.mark.parametrize("env_id", ["Labyrinth-v0", "LabyrinthLocal-v0"])
def test_check_env_passes(env_id):
    env = gym.make(env_id, maze="classic")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_observation_layout(open_env):
    obs, info = open_env.reset(seed=1)
    vec = obs["observation"]
    assert vec.dtype == np.float32 and vec.shape == (4 * HISTORY,)
    for key in ("achieved_goal", "desired_goal"):
        assert obs[key].dtype == np.float32 and obs[key].shape == (2,)
    for _ in range(20):
        obs, *_ = open_env.step(np.array([1.0, 0.5], np.float32))
    vec = obs["observation"]
    pos = vec[: 2 * HISTORY].reshape(HISTORY, 2)
    tilt = vec[2 * HISTORY : 4 * HISTORY].reshape(HISTORY, 2)
    np.testing.assert_allclose(pos[-1], obs["achieved_goal"])
    np.testing.assert_allclose(tilt[-1], open_env.unwrapped.board.tilt(), atol=1e-6)
    assert np.all(np.diff(pos[:, 0]) > 0), "positions are ordered oldest first"
    with_map = gym.make("Labyrinth-v0", maze="classic", include_map=True)
    o, _ = with_map.reset(seed=0)
    m = with_map.unwrapped.maze
    assert o["observation"].shape == (4 * HISTORY + m.walls.size,)
    np.testing.assert_array_equal(o["observation"][4 * HISTORY :].reshape(m.shape), m.free)
    with_map.close()


def test_same_seed_same_observations():
    def rollout():
        env = gym.make("LabyrinthLocal-v0", maze="classic")
        obs, _ = env.reset(seed=42)
        rng = np.random.default_rng(0)
        out = [obs["observation"]]
        for _ in range(60):
            obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            out.append(obs["observation"])
            if term or trunc:
                obs, _ = env.reset()
                out.append(obs["observation"])
        env.close()
        return np.array(out)

    np.testing.assert_array_equal(rollout(), rollout())


def test_compute_reward_batched_equals_scalar():
    env = gym.make("Labyrinth-v0", maze="open", collision_penalty=0.5).unwrapped
    rng = np.random.default_rng(3)
    ach = rng.uniform(-0.1, 0.1, (64, 2))
    des = ach + rng.normal(0, 0.01, (64, 2))
    infos = np.array([{"collisions_step": int(k)} for k in rng.integers(0, 3, 64)])
    batched = env.compute_reward(ach, des, infos)
    scalar = np.array(
        [env.compute_reward(a, d, i) for a, d, i in zip(ach, des, infos, strict=True)]
    )
    assert batched.shape == (64,)
    np.testing.assert_array_equal(batched, scalar)
    assert set(np.unique(env.compute_reward(ach, des, None))) <= {-1.0, 0.0}
    assert (env.compute_reward(ach, ach, None) == 0).all()
    env.close()


@pytest.mark.parametrize("action, axis", [((1.0, 0.0), 0), ((0.0, 1.0), 1)])
def test_action_direction(open_env, action, axis):
    obs, _ = open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.1, 0.1)})
    start = obs["achieved_goal"].copy()
    for _ in range(40):
        obs, *_ = open_env.step(np.array(action, np.float32))
    moved = obs["achieved_goal"] - start
    assert moved[axis] > 0.01
    assert abs(moved[1 - axis]) < 0.2 * moved[axis]


def test_success_terminates_with_zero_reward(open_env):
    open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.003, 0.0)})
    _, reward, terminated, truncated, info = open_env.step(np.zeros(2, np.float32))
    assert info["is_success"] and terminated and not truncated and reward == 0.0


def test_truncation_and_sparse_reward():
    env = gym.make("Labyrinth-v0", maze="open", max_steps=7)
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.08, 0.08)})
    rewards = []
    for i in range(7):
        _, r, term, trunc, info = env.step(np.zeros(2, np.float32))
        rewards.append(r)
        assert not term
        assert trunc == (i == 6)
    assert rewards == [-1.0] * 7 and not info["is_success"]
    env.close()


def test_success_speed_requires_a_slow_arrival():
    env = gym.make("Labyrinth-v0", maze="open", success_speed=0.01, goal_tolerance=0.02).unwrapped
    env.reset(seed=0, options={"start": (-0.05, 0.0), "goal": (0.0, 0.0)})
    passed_fast = False
    for _ in range(100):
        _, _, term, _, info = env.step(np.array([1.0, 0.0], np.float32))
        if info["distance"] <= 0.02 and info["speed"] > 0.01:
            passed_fast = True
            assert not info["is_success"]
        if term:
            break
    assert passed_fast
    env.close()


def test_collisions_are_counted_and_penalised():
    env = gym.make("Labyrinth-v0", maze="open", collision_penalty=1.0)
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (-0.1, -0.1)})
    total, worst = 0, 0.0
    for _ in range(150):
        _, r, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        worst = min(worst, r)
        if term or trunc:
            break
    total = info["collisions"]
    assert total >= 1 and worst <= -2.0
    env.close()


def test_hole_terminates_episode():
    m = Maze.named("holes")
    env = gym.make("Labyrinth-v0", maze=m)
    hole = m.cell_to_world(np.argwhere(m.holes)[0])
    # Place the ball next to the hole and tilt towards it along the open side.
    for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        nb = hole + np.array(d) * m.cell_size
        if m.is_free_point(nb):
            break
    env.reset(seed=0, options={"start": nb, "goal": m.cell_to_world(m.goal)})
    action = -np.array(d, np.float32)
    for _ in range(200):
        _, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert term and info["hole"] and not info["is_success"]
    env.close()


def test_local_goals_are_near_and_in_sight():
    env = gym.make("LabyrinthLocal-v0", maze="classic").unwrapped
    r = env.clearance
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        a, g = obs["achieved_goal"].astype(float), obs["desired_goal"].astype(float)
        d = np.linalg.norm(g - a)
        assert d <= env.max_goal_dist + 1e-6
        assert env.maze.segment_clear(a, g, r - 1e-4)
    env.close()


def test_random_start_goal_from_seeded_generator():
    env = gym.make("Labyrinth-v0", maze="open")
    a = env.reset(seed=5)[0]
    b = env.reset(seed=5)[0]
    c = env.reset(seed=6)[0]
    np.testing.assert_array_equal(a["desired_goal"], b["desired_goal"])
    assert not np.array_equal(a["desired_goal"], c["desired_goal"])
    env.close()


def test_bad_input_refused(open_env):
    open_env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        open_env.step(np.array([np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="2 entries"):
        open_env.step(np.zeros(3, np.float32))
    classic = gym.make("Labyrinth-v0", maze="classic")
    with pytest.raises(LayoutError, match="start .* on a wall"):
        classic.reset(options={"start": (classic.unwrapped.maze.cell_to_world((0, 0)))})
    with pytest.raises(LayoutError, match="goal .* outside the board"):
        classic.reset(options={"goal": (5.0, 5.0)})
    with pytest.raises(ValueError, match="unknown reset option"):
        classic.reset(options={"speed": 1})
    classic.close()
    with pytest.raises(ValueError, match="max_tilt_deg"):
        gym.make("Labyrinth-v0", maze="open", max_tilt_deg=30)
    with pytest.raises(LayoutError, match="unknown layout 'nowhere'"):
        gym.make("Labyrinth-v0", maze="nowhere")


def test_gym_time_limit_decides_when_given():
    """max_episode_steps of gym.make decides, even beyond the env's own default limit."""
    env = gym.make("Labyrinth-v0", maze="open", max_episode_steps=40, max_steps=7)
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.08, 0.08)})
    for i in range(40):
        *_, term, trunc, info = env.step(np.zeros(2, np.float32))
        assert not term and trunc == (i == 39)
    env.close()
    own = gym.make("Labyrinth-v0", maze="classic").unwrapped.max_steps
    long = gym.make("Labyrinth-v0", maze="classic", max_episode_steps=own + 50)
    long.reset(seed=0)  # the layout's start and goal; the ball stays at the start
    steps, trunc = 0, False
    while not trunc:
        *_, term, trunc, _ = long.step(np.zeros(2, np.float32))
        steps += 1
        assert not term
    assert steps == own + 50
    long.close()


def test_default_limit_grows_with_the_layout():
    from maze import generate
    from maze.env import LabyrinthEnv

    limits = []
    for m in (Maze.named("open"), Maze.named("classic"), Maze.named("large"),
              generate("backtracker", 51, 51, seed=0)):
        env = LabyrinthEnv(m)
        limits.append(env.max_steps)
        env.close()
    assert limits == sorted(limits) and limits[0] > 1000 and limits[-1] > 4 * limits[1]
    env = LabyrinthEnv("open", max_steps=9)
    assert env.max_steps == 9
    env.close()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"goal_tolerance": float("nan")}, "goal_tolerance"),
    ({"goal_tolerance": 0.0}, "goal_tolerance"),
    ({"collision_penalty": float("nan")}, "collision_penalty"),
    ({"collision_penalty": -1.0}, "collision_penalty"),
    ({"success_speed": float("inf")}, "success_speed"),
    ({"max_tilt_deg": float("nan")}, "max_tilt_deg"),
    ({"max_steps": 0}, "max_steps"),
    ({"max_steps": 2.5}, "max_steps"),
    ({"render_size": (-5, 10)}, "width"),
    ({"render_size": (0, 0)}, "width"),
    ({"render_size": 64}, "render_size"),
    ({"map_cell": -0.01}, "map_cell"),
    ({"include_map": "yes"}, "include_map"),
    ({"ball": "lead"}, "unknown ball preset"),
])
def test_numeric_arguments_are_checked(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("Labyrinth-v0", maze="open", **kwargs)


def test_human_rendering_without_a_display_raises(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="display"):
        gym.make("Labyrinth-v0", maze="open", render_mode="human")


def test_closed_env_refuses_to_go_on():
    env = gym.make("Labyrinth-v0", maze="open")
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.unwrapped.step(np.zeros(2, np.float32))
    with pytest.raises(RuntimeError, match="closed"):
        env.unwrapped.reset(seed=0)


# ---------------------------------------------------------------------------- velocity goals
def test_velocity_goals_are_position_and_velocity():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True, moving_goal_share=1.0)
    obs, _ = env.reset(seed=0)
    for key in ("achieved_goal", "desired_goal"):
        assert obs[key].shape == (4,) and obs[key].dtype == np.float32
        assert env.observation_space[key].shape == (4,)
    goal = obs["desired_goal"]
    hop = goal[:2] - obs["achieved_goal"][:2]
    speed = np.hypot(*goal[2:])
    base = env.unwrapped
    assert base.goal_speed[0] - 1e-6 <= speed <= base.goal_speed[1] + 1e-6
    assert speed <= np.sqrt(2 * base.goal_accel * np.hypot(*hop)) + 1e-6
    cos = float(goal[2:] @ hop) / (speed * np.hypot(*hop))
    assert cos >= np.cos(np.deg2rad(45)) - 1e-6  # along the hop, turned by <= 45 degrees
    for _ in range(15):
        obs, _, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
    np.testing.assert_allclose(obs["achieved_goal"][:2], obs["observation"][6:8])
    np.testing.assert_allclose(obs["achieved_goal"][2:], info["ball_velocity"], atol=1e-6)
    assert obs["achieved_goal"][2] > 0.02  # rolling to +x
    env.close()
    plain = gym.make("LabyrinthLocal-v0", maze="open")  # the default stays position-only
    assert plain.reset(seed=0)[0]["desired_goal"].shape == (2,)
    plain.close()


def test_velocity_goal_success_needs_both_tolerances():
    env = gym.make("Labyrinth-v0", maze="open", goal_velocity=True)
    base = env.unwrapped
    # The ball at rest on its goal: success when the goal is at rest, not when it is at speed.
    _, info = env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.0, 0.0)})
    assert info["is_success"]
    _, info = env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.0, 0.0, 0.1, 0.0)})
    assert not info["is_success"] and info["velocity_error"] == pytest.approx(0.1)
    g = np.array([0.0, 0.0, 0.2, 0.0])
    tol = base.velocity_tolerance + base.velocity_rel_tolerance * 0.2  # 2.5 cm/s + 25 %
    cases = {(0.005, 0.0, 0.2, 0.0): 0.0, (0.005, 0.0, 0.2 + 0.99 * tol, 0.0): 0.0,
             (0.0, 0.0, 0.2 + 1.01 * tol, 0.0): -1.0, (0.011, 0.0, 0.2, 0.0): -1.0}
    for ach, want in cases.items():
        assert base.compute_reward(np.array(ach), g, {}) == want
    with pytest.raises(ValueError, match="goal_velocity"):
        env.reset(options={"goal_velocity": (5.0, 0.0)})
    pos = gym.make("Labyrinth-v0", maze="open")
    with pytest.raises(ValueError, match="goal_velocity=True"):
        pos.reset(options={"goal_velocity": (0.1, 0.0)})
    pos.close()
    env.close()


def test_velocity_reward_batched_equals_scalar():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True)
    base = env.unwrapped
    rng = np.random.default_rng(0)
    desired = np.concatenate([rng.uniform(-0.05, 0.05, (300, 2)),
                              rng.uniform(-0.2, 0.2, (300, 2)) * (rng.random((300, 1)) < 0.5)], 1)
    achieved = desired + np.concatenate([rng.normal(0, 0.008, (300, 2)),
                                         rng.normal(0, 0.03, (300, 2))], 1)
    batched = base.compute_reward(achieved, desired, [{}] * 300)
    scalar = np.array([base.compute_reward(a, d, {}) for a, d in zip(achieved, desired,
                                                                       strict=True)])
    assert batched.shape == (300,)
    np.testing.assert_array_equal(batched, scalar)
    assert 0.1 < (batched == 0).mean() < 0.9  # both outcomes occur
    np.testing.assert_array_equal(batched == 0, base.goal_success(achieved, desired))
    env.close()


def test_arrival_ends_an_episode_whatever_the_velocity():
    env = gym.make("Labyrinth-v0", maze="open", goal_velocity=True, arrival_ends=True)
    base = env.unwrapped
    env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.03, 0.0)})
    terminated, t = False, 0
    while not terminated and t < 300:  # full tilt at the goal: it arrives fast
        _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], np.float32))
        t += 1
    assert terminated and info["distance"] <= 0.01 and info["speed"] > 0.1
    assert not info["is_success"] and reward == -1.0
    ach = np.array([[0.025, 0.0, 0.3, 0.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(base.goal_arrived(ach, np.array([0.03, 0.0, 0.0, 0.0])),
                                  [True, False])
    free = gym.make("Labyrinth-v0", maze="open", goal_velocity=True).unwrapped
    assert not free.goal_arrived(ach, np.array([0.03, 0.0, 0.0, 0.0])).any()
    env.close()
    free.close()


def test_a_hop_longer_than_the_board_is_refused_by_name():
    with pytest.raises(ValueError, match=r"min_goal_dist=0.5 m is longer than any hop on "
                                         r"'wooden' \(0.276 x 0.231 m"):
        gym.make("LabyrinthLocal-v0", maze="wooden", min_goal_dist=0.5, max_goal_dist=0.6)


def test_numpy_sizes_are_accepted_and_bad_ones_printed_plainly():
    env = gym.make("Labyrinth-v0", maze="open", render_mode="rgb_array",
                   render_size=(np.float64(64), np.int64(48)))
    env.reset(seed=0)
    assert env.render().shape == (48, 64, 3)
    env.close()
    with pytest.raises(ValueError, match=r"goal_tolerance must be a finite number > 0, got "
                                         r"-0.001$"):
        gym.make("Labyrinth-v0", maze="open", goal_tolerance=np.float64(-0.001))
    with pytest.raises(ValueError, match=r"max_steps must be a positive integer or None, got 0$"):
        gym.make("Labyrinth-v0", maze="open", max_steps=np.int64(0))
