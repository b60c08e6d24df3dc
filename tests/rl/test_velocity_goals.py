"""Velocity goals end to end: HER relabelling of (x, y, vx, vy) goals, chained hops, vector
collection, input features, checkpoint sizes, the ddpg controller with a moving reference, and
one seeded learning test on the board's velocity-goal task."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

import maze  # noqa: F401  (registers the env ids)
from controllers import Reference, make_controller
from maze.wrappers import ActionRepeat, ChainedHops
from rl import DDPG, CheckpointError, HerReplayBuffer, check_env_dims
from rl.collect import VectorCollector, make_vector_env
from rl.pointmass import PointMassGoalEnv
from rl.train import TrainConfig, evaluate, make_agent_and_buffer, train


@pytest.fixture(scope="module")
def vel_env():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True)
    yield env
    env.close()


def board_episode(env, steps: int, seed: int):
    """A real episode on the board: random tilts held for 5 steps, ``steps`` steps long."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    o, ag, g, a, r, term = [obs["observation"]], [obs["achieved_goal"]], [], [], [], []
    action = np.zeros(2, np.float32)
    for t in range(steps):
        if t % 5 == 0:
            action = rng.uniform(-1, 1, 2).astype(np.float32)
        g.append(obs["desired_goal"])
        obs, reward, terminated, _, _ = env.step(action)
        o.append(obs["observation"])
        ag.append(obs["achieved_goal"])
        a.append(action)
        r.append(reward)
        term.append(terminated)
        if terminated:
            break
    return [np.asarray(x) for x in (o, ag, g, a, r, term)]


@pytest.mark.parametrize("strategy", ["next", "future", "final"])
def test_her_relabels_the_whole_velocity_goal(vel_env, strategy):
    base = vel_env.unwrapped
    buf = HerReplayBuffer(4, 40, 16, 4, 2, base.compute_reward, strategy=strategy,
                          relabel_ratio=1.0, rng=np.random.default_rng(0))
    obs, ag, g, a, r, term = board_episode(vel_env, 40, seed=3)
    assert ag.shape[1] == 4 and np.abs(ag[:, 2:]).max() > 0.01  # the ball moved: velocities
    buf.store_episode(obs, ag, g, a, r, term)
    b = buf.sample(400)
    L = len(a)
    # Each relabelled goal is one whole achieved goal (position and velocity) of the episode.
    match = (np.abs(b.goal[:, None, :] - ag[None, :, :]).max(axis=2) == 0)
    goal_t = np.argmax(match, axis=1)
    assert match.any(axis=1).all()
    if strategy == "next":
        np.testing.assert_array_equal(goal_t, b.t + 1)
    elif strategy == "final":
        np.testing.assert_array_equal(goal_t, L)
    else:
        assert (goal_t >= b.t + 1).all() and (goal_t <= L).all()
    expected = base.compute_reward(ag[b.t + 1], b.goal, None)
    np.testing.assert_array_equal(b.reward, expected)
    np.testing.assert_array_equal(b.done, (expected == 0).astype(np.float32) * 1.0)
    if strategy == "next":  # the next achieved goal is met exactly, velocity included
        np.testing.assert_array_equal(b.reward, 0.0)
    if strategy != "next":  # not every relabelled goal is met: the comparison is real
        assert (b.reward == -1).any() and (b.reward == 0).any()


def test_arrival_ending_relabelled_transitions_are_terminal():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True, arrival_ends=True)
    base = env.unwrapped
    agent, buf = make_agent_and_buffer(ActionRepeat(base, 1), 0, capacity=4,
                                       max_episode_steps=60, buffer_kwargs={
                                           "strategy": "future", "relabel_ratio": 1.0})
    assert buf.compute_done == base.goal_arrived  # wired from the env
    obs, ag, g, a, r, term = board_episode(env, 60, seed=1)
    buf.store_episode(obs, ag, g, a, r, term)
    b = buf.sample(500)
    arrived = base.goal_arrived(ag[b.t + 1], b.goal)
    np.testing.assert_array_equal(b.done, (arrived | (b.reward == 0)).astype(np.float32))
    assert (arrived & (b.reward == -1)).any()  # arrived too fast for the goal: a failure
    env.close()


def test_chained_hops_pass_goals_at_speed_and_end_at_rest():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True, moving_goal_share=1.0,
                   max_steps=900).unwrapped
    chain = ChainedHops(env, hops=3, hop_steps=300)
    obs, _ = chain.reset(seed=2)
    assert np.hypot(*obs["desired_goal"][2:]) > 0  # the first hop is passed at speed
    goals = [obs["desired_goal"].copy()]
    # Put the ball on each goal with its velocity by teleporting the state the wrapper reads.
    for _ in range(2):
        ball = np.concatenate([chain.goal[:2], chain.goal[2:]]).astype(np.float32)
        assert env.goal_success(ball, chain.goal)
        chain.goal = chain.goal  # the wrapper's own goal
        nxt = chain._next_goal(ball.astype(np.float64))
        chain._hop += 1
        chain.goal = nxt
        goals.append(nxt)
    assert np.hypot(*goals[1][2:]) > 0  # an intermediate hop: at speed
    np.testing.assert_array_equal(goals[2][2:], 0.0)  # the last hop: at rest
    for prev, goal in zip(goals, goals[1:], strict=False):
        d = np.hypot(*(goal[:2] - prev[:2]))
        assert env.min_goal_dist - 1e-9 <= d <= env.max_goal_dist + 1e-9
    env.close()


def test_chained_hops_recompute_success_with_the_velocity():
    env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True, max_steps=300).unwrapped
    chain = ChainedHops(env, hops=2, hop_steps=150)
    obs, _ = chain.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.0, 0.0),
                                          "goal_velocity": (0.2, 0.0)})
    _, reward, terminated, _, info = chain.step(np.zeros(2, np.float32))
    assert info["distance"] < 0.01 and not info["is_success"] and reward == -1.0
    assert not terminated  # on the goal, but at rest instead of 0.2 m/s
    env.close()


def _vector_transitions(seed: int) -> list[np.ndarray]:
    make = functools.partial(PointMassGoalEnv, max_episode_steps=15, double_integrator=True,
                             velocity_goals=True)
    venv = make_vector_env(make, 3)
    agent = DDPG(4, 4, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(seed))
    venv.reset(seed=seed)
    collector = VectorCollector(venv, 15)
    eps = collector.collect(agent, 7) + collector.collect(agent, 4)
    venv.close()
    return [np.concatenate([e["obs"].ravel(), e["achieved_goal"].ravel(), e["action"].ravel(),
                            [e["env"]]]) for e in eps]


def test_vector_collection_same_seed_same_transitions():
    a, b, c = _vector_transitions(0), _vector_transitions(0), _vector_transitions(1)
    assert len(a) == len(b) >= 11
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert any(len(x) != len(z) or not np.array_equal(x, z) for x, z in zip(a, c, strict=False))
    envs = {int(x[-1]) for x in a}
    assert envs == {0, 1, 2}  # every env contributes episodes


def test_vector_collector_episodes_are_whole_and_consistent():
    make = functools.partial(PointMassGoalEnv, max_episode_steps=10)
    venv = make_vector_env(make, 2)
    venv.reset(seed=4)
    agent = DDPG(2, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0))
    for ep in VectorCollector(venv, 10).collect(agent, 6):
        L = len(ep["action"])
        assert ep["obs"].shape == (L + 1, 2) and ep["achieved_goal"].shape == (L + 1, 2)
        assert ep["desired_goal"].shape == (L, 2) and 1 <= L <= 10
        # The point moves by 0.1 x action (kinematic mode): the record is one episode's.
        step = np.clip(ep["obs"][:-1] + 0.1 * np.clip(ep["action"], -1, 1), -1, 1)
        np.testing.assert_allclose(step, ep["obs"][1:], atol=1e-6)
    venv.close()


def test_relative_features_read_velocity_and_the_goal_from_the_ball():
    agent = DDPG(16, 4, 2, hidden_sizes=(8, 8), features="relative",
                 rng=np.random.default_rng(0))
    pos = np.array([[0.0, 0.0], [0.001, 0.0], [0.002, 0.001], [0.004, 0.001]])
    obs = np.concatenate([pos.ravel(), np.full(8, 0.05)])
    goal = np.array([0.03, 0.02, 0.1, 0.0])
    f_obs, f_goal = agent.input_features(obs, goal)
    np.testing.assert_allclose(f_obs[:2], pos[-1])
    np.testing.assert_allclose(f_obs[2:8], [0.1, 0.0, 0.1, 0.1, 0.2, 0.0])  # m/s, oldest first
    np.testing.assert_allclose(f_obs[8:], 0.05)
    np.testing.assert_allclose(f_goal, [0.026, 0.019, 0.1, 0.0])
    raw = DDPG(16, 4, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0))
    assert raw.input_features(obs, goal)[0] is obs
    with pytest.raises(ValueError, match="at least 16"):
        DDPG(4, 4, 2, features="relative")


def test_checkpoint_of_other_goal_size_or_features_is_refused(tmp_path, vel_env):
    pos_env = gym.make("LabyrinthLocal-v0", maze="open")
    vel = DDPG(16, 4, 2, hidden_sizes=(8, 8), features="relative",
               rng=np.random.default_rng(0))
    vel.save(tmp_path / "vel.pt")
    pos = DDPG(16, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0))
    pos.save(tmp_path / "pos.pt")
    config = DDPG.read_checkpoint(tmp_path / "pos.pt")["config"]
    with pytest.raises(CheckpointError, match=r"pos\.pt.*desired_goal shape \(2,\).*\(4,\)"):
        check_env_dims(tmp_path / "pos.pt", config, vel_env)
    vconfig = DDPG.read_checkpoint(tmp_path / "vel.pt")["config"]
    with pytest.raises(CheckpointError, match=r"vel\.pt.*desired_goal shape \(4,\).*\(2,\)"):
        check_env_dims(tmp_path / "vel.pt", vconfig, pos_env)
    check_env_dims(tmp_path / "vel.pt", vconfig, pos_env, velocity_goal_ok=True)
    with pytest.raises(CheckpointError, match=r"pos\.pt.*goal_dim 2 does not match.* 4"):
        DDPG(16, 4, 2, hidden_sizes=(8, 8)).load(tmp_path / "pos.pt")
    with pytest.raises(CheckpointError, match=r"vel\.pt.*features 'relative'.*'raw'"):
        DDPG(16, 4, 2, hidden_sizes=(8, 8)).load(tmp_path / "vel.pt")
    # The controller: a position policy on a velocity-goal env is refused, naming both shapes.
    with pytest.raises(CheckpointError, match=r"pos\.pt.*\(2,\).*\(4,\)"):
        make_controller("ddpg", env=vel_env, checkpoint=str(tmp_path / "pos.pt"))
    # Resuming a run with another goal size is refused by the agent's own load.
    DDPG(16, 4, 2, hidden_sizes=(8, 8)).save(tmp_path / "vel_raw.pt")
    agent, buffer = make_agent_and_buffer(pos_env, 0, capacity=4,
                                          agent_kwargs={"hidden_sizes": (8, 8)})
    with pytest.raises(CheckpointError, match=r"vel_raw\.pt.*goal_dim 4 does not match.* 2"):
        train(pos_env, agent, buffer, TrainConfig(n_epochs=1, n_cycles=1, progress=False),
              resume=tmp_path / "vel_raw.pt")
    pos_env.close()


def test_controller_turns_the_reference_into_a_position_and_velocity_goal(tmp_path):
    env = gym.make("Labyrinth-v0", maze="open")  # a plan follower's env: position goals
    agent = DDPG(16, 4, 2, hidden_sizes=(8, 8), features="relative",
                 rng=np.random.default_rng(0))
    agent.save(tmp_path / "vel.pt", extra={"action_repeat": 5})
    c = make_controller("ddpg", env=env, checkpoint=str(tmp_path / "vel.pt"))
    obs, _ = env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.1, 0.0)})
    c.reset(obs)
    xs = np.linspace(0.005, 0.1, 20)
    ref = Reference(np.stack([xs, np.zeros(20)], 1), np.stack([np.full(20, 0.2), np.zeros(20)], 1))
    goal = c.goal(obs, (0.1, 0.0), reference=ref)
    k = int(np.flatnonzero(xs >= c.lead)[0])  # the first point >= lead (3 cm) from the ball
    np.testing.assert_allclose(goal, [xs[k], 0.0, 0.2, 0.0], atol=1e-6)
    # A waypoint within max_hop (6 cm) is the goal at rest; a farther one is approached through
    # a point 6 cm ahead passed at min(0.15, sqrt(2 * 0.3 * (d - 0.06))) m/s.
    np.testing.assert_allclose(c.goal(obs, (0.0, 0.05)), [0.0, 0.05, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(c.goal(obs, (0.0, -0.07)),
                               [0.0, -0.06, 0.0, -np.sqrt(2 * 0.3 * 0.01)], atol=1e-6)
    np.testing.assert_allclose(c.goal(obs, (0.0, 0.2)), [0.0, 0.06, 0.0, 0.15], atol=1e-6)
    near = Reference(np.array([[0.01, 0.0], [0.012, 0.0]]), np.zeros((2, 2)))
    np.testing.assert_allclose(c.goal(obs, (0.1, 0.0), reference=near), [0.012, 0, 0, 0],
                               atol=1e-6)
    # Within 4 cm of the episode's own goal the goal point is 8 mm short of it, at 2 cm/s.
    obs2, _ = env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.03, 0.0)})
    np.testing.assert_allclose(c.goal(obs2, (0.03, 0.0)), [0.022, 0.0, 0.02, 0.0], atol=1e-6)
    plain = make_controller("ddpg", env=env, checkpoint=str(tmp_path / "vel.pt"),
                            creep_distance=0.0)
    np.testing.assert_allclose(plain.goal(obs2, (0.03, 0.0)), [0.03, 0.0, 0.0, 0.0], atol=1e-6)
    # Acting on a moving reference holds each action for the repeat (5 steps).
    actions = []
    for i in range(6):
        moved = Reference(ref.pos + 0.001 * i, ref.vel)
        actions.append(c.act(obs, (0.1, 0.0), reference=moved))
    assert all(np.array_equal(actions[0], x) for x in actions[:5])
    expected = agent.act(obs["observation"], c.goal(obs, (0.1, 0.0), Reference(
        ref.pos + 0.005, ref.vel)), deterministic=True)
    np.testing.assert_allclose(actions[5], expected, atol=1e-6)
    env.close()


@pytest.mark.slow
def test_ddpg_her_learns_velocity_goals_on_the_board():
    """Seeded: 128 training episodes of velocity-goal hops on the real board (open layout),
    then 60 held-out hops from rest to a goal at rest or passed at speed."""
    def make(seed_env: bool = False):
        env = gym.make("LabyrinthLocal-v0", maze="open", goal_velocity=True,
                       max_steps=150).unwrapped
        return ActionRepeat(env, 5)

    venv = make_vector_env(make, 4)
    agent, buffer = make_agent_and_buffer(
        venv, 0, capacity=200, max_episode_steps=30,
        agent_kwargs={"hidden_sizes": (128, 128), "features": "relative", "gamma": 0.95,
                      "action_l2": 0.05, "tau": 0.05},
        buffer_kwargs={"strategy": "future", "k": 4})
    config = TrainConfig(n_epochs=1, n_cycles=16, n_episodes_per_cycle=8, n_batches=50,
                         batch_size=256, n_eval_episodes=0, target_update="batch", seed=0,
                         progress=False)
    train(venv, agent, buffer, config)
    venv.close()
    test_env = make()
    test_env.reset(seed=1234)
    success, _ = evaluate(test_env, agent, n_episodes=60, max_steps=30)
    test_env.close()
    assert success >= 0.6  # an untrained policy: 0-5 %
