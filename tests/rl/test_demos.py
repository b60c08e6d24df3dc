"""Tests of rl/demos.py: demonstration files, their refusals, the teacher and learning from
demonstrations."""

from __future__ import annotations

import numpy as np
import pytest

from maze.observation import ObsLayout
from rl.demos import DemoError, load_demos, read_demos, save_demos
from rl.pointmass import PointMassGoalEnv
from rl.train import TrainConfig, evaluate, make_agent_and_buffer, rollout, train

LAYOUT = ObsLayout(4, 0.01, (("wall_rays(50mm)", 16), ("hole_rays(50mm)", 16)))
BOARDS = [("board-a", (0.276, 0.231)), ("board-b", (0.2, 0.2))]


def fake_episodes(n=3, obs_dim=LAYOUT.size, goal_dim=4, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        L = 5 + i
        out.append({"obs": rng.normal(size=(L + 1, obs_dim)).astype(np.float32),
                    "achieved_goal": rng.normal(size=(L + 1, goal_dim)).astype(np.float32),
                    "desired_goal": rng.normal(size=(L, goal_dim)).astype(np.float32),
                    "action": rng.uniform(-1, 1, size=(L, 2)).astype(np.float32),
                    "reward": -np.ones(L, np.float32), "terminated": np.zeros(L, bool),
                    "layout": i % 2})
    return out


def save(path, episodes=None, **kw):
    args = dict(obs_layout=LAYOUT, goal_dim=4, action_dim=2, action_repeat=5, boards=BOARDS,
                teacher="cmpc")
    args.update(kw)
    return save_demos(path, episodes or fake_episodes(), **args)


def test_a_demonstration_file_round_trips(tmp_path):
    eps = fake_episodes()
    path = save(tmp_path / "d.npz", eps, extra={"teacher_success": 0.5})
    meta, back = load_demos(path, obs_layout=LAYOUT, goal_dim=4, action_dim=2, action_repeat=5,
                            boards=BOARDS)
    assert meta["teacher"] == "cmpc" and meta["extra"]["teacher_success"] == 0.5
    assert len(back) == 3
    for a, b in zip(eps, back, strict=True):
        for key in ("obs", "achieved_goal", "desired_goal", "action", "reward", "terminated"):
            np.testing.assert_array_equal(a[key], b[key])
        assert a["layout"] == b["layout"]


def test_demonstrations_of_another_observation_or_size_are_refused_naming_the_file(tmp_path):
    path = save(tmp_path / "demo.npz")
    name = str(path)
    other = ObsLayout(4, 0.01, (("wall_rays(50mm)", 8), ("hole_rays(50mm)", 8)))
    with pytest.raises(DemoError, match=rf"{name}.*another observation.*wall_rays\(50mm\)\[16\]"):
        load_demos(path, obs_layout=other, goal_dim=4, action_dim=2, action_repeat=5)
    with pytest.raises(DemoError, match=rf"{name}.*action_repeat 5 does not match the env's 1"):
        load_demos(path, obs_layout=LAYOUT, goal_dim=4, action_dim=2, action_repeat=1)
    with pytest.raises(DemoError, match=rf"{name}.*goal_dim 4 does not match the env's 2"):
        load_demos(path, obs_layout=LAYOUT, goal_dim=2, action_dim=2, action_repeat=5)
    bigger = [("board-a", (0.3, 0.3)), ("board-b", (0.2, 0.2))]
    with pytest.raises(DemoError, match=rf"{name}: board 'board-a' was 0.276 x 0.231 m when "
                                        r"recorded, the task's is 0.3 x 0.3 m"):
        load_demos(path, obs_layout=LAYOUT, goal_dim=4, action_dim=2, action_repeat=5,
                   boards=bigger)
    with pytest.raises(DemoError, match=rf"{name}: board 'board-b' is not a board of this task"):
        load_demos(path, obs_layout=LAYOUT, goal_dim=4, action_dim=2, action_repeat=5,
                   boards=BOARDS[:1])


def test_a_file_whose_arrays_have_the_wrong_shape_is_refused_naming_it(tmp_path):
    # episodes of 20 observation entries under a record that says 48
    path = save(tmp_path / "short.npz", fake_episodes(obs_dim=20))
    with pytest.raises(DemoError, match=rf"{path}: obs has shape \(21, 20\), its record says "
                                        r"\(21, 48\)"):
        read_demos(path)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(DemoError, match="junk.npz: not a readable .npz"):
        read_demos(tmp_path / "junk.npz")
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        read_demos(tmp_path / "missing.npz")


class PDTeacher:
    """Drives the double-integrator point mass to its goal (a PD law): a decent teacher."""

    def act(self, obs, goal, deterministic=True):
        return np.clip(4.0 * (goal[:2] - obs[:2]) - 1.5 * obs[2:4], -1, 1).astype(np.float32)


@pytest.mark.slow
def test_ddpg_learns_from_demonstrations_with_a_q_filter():
    """Seeded: 1200 gradient steps with a demonstration buffer and BC + Q-filter make a policy
    that reaches most goals of the double integrator (72 % of 50 when written; the teacher
    100 %; without demonstrations 900 steps of the same schedule reached none)."""
    env = PointMassGoalEnv(double_integrator=True, max_episode_steps=40)
    agent, buffer = make_agent_and_buffer(
        env, 0, capacity=200,
        agent_kwargs={"hidden_sizes": (64, 64), "bc_weight": 10.0, "q_filter": True,
                      "action_l2": 0.05, "gamma": 0.95})
    _, demo_buffer = make_agent_and_buffer(env, 1, capacity=40)
    env.reset(seed=100)
    teacher = PDTeacher()
    for _ in range(30):
        ep = rollout(env, teacher, True, 40)
        demo_buffer.store_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"],
                                  ep["action"], ep["reward"], ep["terminated"])
        agent.observe_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"])
    config = TrainConfig(n_epochs=4, n_cycles=5, n_episodes_per_cycle=2, n_batches=60,
                         batch_size=64, demo_batch_size=32, n_eval_episodes=10, seed=0,
                         progress=False)
    train(env, agent, buffer, config, demo_buffer=demo_buffer)
    env.reset(seed=7)
    success, _ = evaluate(env, agent, 50, 40)
    assert success >= 0.6
