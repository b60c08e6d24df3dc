"""Tests of rl/replay.py: HER strategies, wrap-around integrity, save / load."""

import numpy as np
import pytest

from rl.replay import CheckpointError, HerReplayBuffer

GOAL = 99.0  # the episodes' desired goal, never reached


class CountingReward:
    """Sparse reward on 1-D goals (success within 0.5) that counts its calls."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def __call__(self, achieved, desired, info):
        self.calls.append(len(achieved))
        return -(np.abs(achieved - desired)[:, 0] > 0.5).astype(np.float32)


def line_episode(length: int, terminated_last: bool = False):
    """Achieved goals 0, 1, ..., length along a line; observation = (position, t)."""
    t = np.arange(length + 1, dtype=np.float32)
    obs = np.stack([t, t], axis=1)
    achieved = t[:, None].copy()
    action = np.stack([t[:-1], -t[:-1]], axis=1)
    reward = -np.ones(length, dtype=np.float32)
    terminated = np.zeros(length, dtype=bool)
    terminated[-1] = terminated_last
    return obs, achieved, np.full(1, GOAL, dtype=np.float32), action, reward, terminated


def make_buffer(strategy, reward_fn=None, seed=0, **kwargs) -> HerReplayBuffer:
    return HerReplayBuffer(
        capacity=4, max_episode_steps=6, obs_dim=2, goal_dim=1, action_dim=2,
        compute_reward=reward_fn if reward_fn is not None else CountingReward(),
        strategy=strategy, rng=np.random.default_rng(seed), **kwargs,
    )


def test_next_relabels_with_the_next_achieved_goal_and_full_reward():
    reward_fn = CountingReward()
    buf = make_buffer("next", reward_fn, relabel_ratio=1.0)
    buf.store_episode(*line_episode(5))
    b = buf.sample(500)
    assert b.relabelled.all()
    np.testing.assert_array_equal(b.goal[:, 0], b.t + 1)  # achieved_goal[t + 1]
    np.testing.assert_array_equal(b.reward, 0.0)
    np.testing.assert_array_equal(b.done, 1.0)  # success ends the episode
    assert reward_fn.calls == [500]  # one vectorised call per sample


def test_next_without_done_on_success_keeps_transitions_open():
    buf = make_buffer("next", relabel_ratio=1.0, done_on_success=False)
    buf.store_episode(*line_episode(5))
    b = buf.sample(200)
    np.testing.assert_array_equal(b.reward, 0.0)
    np.testing.assert_array_equal(b.done, 0.0)


def test_final_relabels_with_the_last_achieved_goal():
    buf = make_buffer("final", relabel_ratio=1.0)
    buf.store_episode(*line_episode(5))
    b = buf.sample(500)
    np.testing.assert_array_equal(b.goal[:, 0], 5.0)
    np.testing.assert_array_equal(b.reward, np.where(b.t == 4, 0.0, -1.0))
    np.testing.assert_array_equal(b.done, (b.reward == 0).astype(np.float32))
    assert set(b.t) == {0, 1, 2, 3, 4}


def test_future_goals_come_from_later_in_the_episode():
    buf = make_buffer("future", relabel_ratio=1.0)
    buf.store_episode(*line_episode(5))
    b = buf.sample(4000)
    goal_t = b.goal[:, 0].astype(int)
    assert (goal_t >= b.t + 1).all() and (goal_t <= 5).all()
    # Every future index is drawn, e.g. from t = 0 all of 1..5.
    assert set(goal_t[b.t == 0]) == {1, 2, 3, 4, 5}
    np.testing.assert_array_equal(b.reward, np.where(goal_t == b.t + 1, 0.0, -1.0))
    np.testing.assert_array_equal(b.done, (b.reward == 0).astype(np.float32))


@pytest.mark.parametrize(("strategy", "k", "ratio"), [("future", 4, 0.8), ("final", 1, 0.5),
                                                      ("next", 3, 0.75), ("none", 4, 0.0)])
def test_relabel_ratio_follows_from_k(strategy, k, ratio):
    buf = make_buffer(strategy, k=k)
    assert buf.relabel_ratio == pytest.approx(ratio)
    buf.store_episode(*line_episode(5))
    b = buf.sample(20000)
    assert b.relabelled.mean() == pytest.approx(ratio, abs=0.015)
    # Rows that were not relabelled keep the env's goal, reward and termination.
    keep = ~b.relabelled
    np.testing.assert_array_equal(b.goal[keep, 0], GOAL)
    np.testing.assert_array_equal(b.reward[keep], -1.0)
    np.testing.assert_array_equal(b.done[keep], 0.0)


def test_failure_termination_stays_terminal_under_any_goal():
    for done_on_success in (True, False):
        buf = make_buffer("future", relabel_ratio=1.0, done_on_success=done_on_success)
        buf.store_episode(*line_episode(3, terminated_last=True))  # e.g. fell into a hole
        b = buf.sample(300)
        last = b.t == 2
        np.testing.assert_array_equal(b.done[last], 1.0)
        expected_open = 1.0 if done_on_success else 0.0
        np.testing.assert_array_equal(b.done[~last], np.where(b.reward[~last] == 0,
                                                              expected_open, 0.0))


def test_short_episodes_sample_only_their_own_steps():
    buf = make_buffer("future", relabel_ratio=1.0)
    buf.store_episode(*line_episode(2))
    b = buf.sample(1000)
    assert set(b.t) == {0, 1}
    assert b.goal.max() <= 2.0


def test_store_refuses_episodes_that_do_not_fit():
    buf = make_buffer("future")
    with pytest.raises(ValueError, match="7 steps"):
        buf.store_episode(*line_episode(7))
    obs, achieved, goal, action, reward, terminated = line_episode(3)
    with pytest.raises(ValueError, match="achieved_goal"):
        buf.store_episode(obs, achieved[:-1], goal, action, reward, terminated)
    with pytest.raises(ValueError, match="empty"):
        buf.sample(4)


def test_unknown_strategy_is_refused():
    with pytest.raises(ValueError, match="'later'"):
        make_buffer("later")


def coded_episode(ep_id: int, length: int):
    """An episode whose every field encodes (episode id, step)."""
    t = np.arange(length + 1, dtype=np.float32)
    obs = np.stack([np.full_like(t, ep_id), t], axis=1)
    achieved = (ep_id * 100 + t)[:, None]
    action = np.stack([np.full(length, ep_id, np.float32), t[:-1]], axis=1)
    goal = np.full(1, ep_id * 100 + 99, dtype=np.float32)
    return obs, achieved, goal, action, -np.ones(length, np.float32), np.zeros(length, bool)


def test_wrapped_buffer_never_mixes_episodes():
    lengths = [6, 2, 5, 1, 3, 6, 2, 4, 1]
    buf = HerReplayBuffer(3, 6, 2, 1, 2, CountingReward(), strategy="future",
                          relabel_ratio=0.5, rng=np.random.default_rng(1))
    for ep_id, length in enumerate(lengths):
        buf.store_episode(*coded_episode(ep_id, length))
    b = buf.sample(5000)
    ep_id = b.obs[:, 0].astype(int)
    assert set(ep_id) == {6, 7, 8}  # only the last three episodes remain
    length = np.asarray(lengths)[ep_id]
    np.testing.assert_array_equal(b.next_obs[:, 0], ep_id)
    np.testing.assert_array_equal(b.action[:, 0], ep_id)
    np.testing.assert_array_equal(b.obs[:, 1], b.t)
    np.testing.assert_array_equal(b.next_obs[:, 1], b.t + 1)
    np.testing.assert_array_equal(b.action[:, 1], b.t)
    assert (b.t < length).all()
    goal = b.goal[:, 0].astype(int)
    np.testing.assert_array_equal(goal // 100, ep_id)
    relabelled_t = goal[b.relabelled] % 100
    assert (relabelled_t >= b.t[b.relabelled] + 1).all()
    assert (relabelled_t <= length[b.relabelled]).all()
    np.testing.assert_array_equal(goal[~b.relabelled] % 100, 99)


def test_save_load_round_trips_arrays_and_sampling_stream(tmp_path):
    buf = make_buffer("future", seed=3)
    for ep_id, length in enumerate([6, 3, 5, 2, 4]):  # wraps once (capacity 4)
        buf.store_episode(*coded_episode(ep_id, length))
    buf.sample(10)  # advance the generator
    path = tmp_path / "replay.npz"
    buf.save(path)
    other = make_buffer("future", seed=12345)
    other.load(path)
    for name in ("obs", "achieved_goal", "desired_goal", "action", "reward", "terminated",
                 "lengths"):
        np.testing.assert_array_equal(getattr(other, name), getattr(buf, name))
    assert (other.pos, other.n_episodes, other.n_stored_total) == (1, 4, 5)
    for _ in range(3):
        a, b = buf.sample(64), other.sample(64)
        for name in ("obs", "goal", "action", "reward", "next_obs", "done", "t"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_load_refuses_corrupt_and_mismatched_files(tmp_path):
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(np.random.default_rng(0).bytes(300))
    with pytest.raises(CheckpointError, match="corrupt.npz"):
        make_buffer("future").load(corrupt)
    path = tmp_path / "replay.npz"
    make_buffer("future").save(path)
    wider = HerReplayBuffer(4, 6, 3, 1, 2, CountingReward())
    with pytest.raises(CheckpointError, match=r"replay.npz: obs_dim 2 does not match .* 3"):
        wider.load(path)


def test_sampling_is_uniform_over_transitions():
    buf = make_buffer("none")
    buf.store_episode(*coded_episode(0, 6))
    buf.store_episode(*coded_episode(1, 1))
    b = buf.sample(14000)
    assert (b.obs[:, 0] == 1).mean() == pytest.approx(1 / 7, abs=0.01)
    assert np.bincount(b.t[b.obs[:, 0] == 0], minlength=6).min() > 1700  # ~2000 each


def test_a_fall_is_worth_fail_reward_whatever_goal_it_is_replayed_with():
    buffer = make_buffer("future", fail_reward=-20.0)
    buffer.store_episode(*line_episode(5, terminated_last=True))  # ended by a fall (reward -1)
    obs, ach, goal, action, reward, term = line_episode(4, terminated_last=True)
    reward[-1] = 0.0  # ended on a success
    buffer.store_episode(obs, ach, goal, action, reward, term)
    batch = buffer.sample(2000)
    fall_last = (batch.episode == 0) & (batch.t == 4)
    assert fall_last.any() and batch.relabelled[fall_last].any()
    assert (batch.reward[fall_last] == -20.0).all() and (batch.done[fall_last] == 1).all()
    success_last = (batch.episode == 1) & (batch.t == 3)
    assert (batch.reward[success_last] == 0.0).all()  # a success stays one
    others = ~fall_last & ~success_last
    assert (batch.reward[others] >= -1.0).all()
    plain = make_buffer("future")
    plain.store_episode(*line_episode(5, terminated_last=True))
    b = plain.sample(500)
    assert (b.reward[(b.t == 4) & b.relabelled] == 0.0).all()  # without it: the final goal "won"
    with pytest.raises(ValueError, match="fail_reward"):
        make_buffer("future", fail_reward=1.0)
