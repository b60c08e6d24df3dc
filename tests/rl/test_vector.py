"""ShardedVectorEnv (rl/vector.py): the same episodes as a SyncVectorEnv, from worker processes."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import maze  # noqa: F401  (registers the env ids)
from rl.collect import VectorCollector, env_rng_states, set_env_rng_states
from rl.vector import ShardedVectorEnv

pytestmark = pytest.mark.slow


def _make(name: str) -> gym.Env:  # (a spawned worker imports this module, and maze with it)
    return gym.make("LabyrinthLocal-v0", maze=name, max_episode_steps=30)


FNS = [functools.partial(_make, n) for n in ("classic", "open", "rooms", "classic", "open")]


def _same(a, b) -> None:
    if isinstance(a, tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _same(x, y)
    elif isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            _same(a[k], b[k])
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _same(x, y)
    else:
        np.testing.assert_array_equal(a, b)


def test_sharded_steps_like_sync_through_resets():
    sync = SyncVectorEnv(FNS, autoreset_mode=AutoresetMode.SAME_STEP,
                         observation_mode="different")
    sharded = ShardedVectorEnv(FNS, workers=2)
    try:
        assert sharded.num_envs == 5 and sharded.workers == 2
        assert sharded.single_action_space == sync.single_action_space
        _same(sharded.reset(seed=7), sync.reset(seed=7))
        rng = np.random.default_rng(0)
        ended = 0
        for _ in range(70):  # past the 30-step limit: autoresets with final observations
            actions = rng.uniform(-1, 1, size=(5, 2)).astype(np.float32)
            a, b = sharded.step(actions), sync.step(actions)
            for x, y in zip(a, b, strict=True):
                _same(x, y)
            ended += int(np.sum(a[2] | a[3]))
        assert ended >= 5
        states = env_rng_states(sharded)
        assert len(states) == 5
        set_env_rng_states(sharded, states)
        assert sharded.get_attr("maze")[2].name == "rooms"
    finally:
        sharded.close()
        sync.close()


def test_the_collector_takes_whole_episodes_from_it():
    from rl import make_agent_and_buffer

    env = ShardedVectorEnv(FNS[:4], workers=2)
    try:
        agent, _ = make_agent_and_buffer(env, 0, capacity=8, max_episode_steps=30,
                                         agent_kwargs={"hidden_sizes": (8,)})
        col = VectorCollector(env, 30)
        episodes = col.collect(agent, 4)
        assert len(episodes) == 4
        assert all(1 <= len(ep["action"]) <= 30 for ep in episodes)
    finally:
        env.close()


def test_a_failing_env_is_named():
    with pytest.raises(RuntimeError, match="worker failed: LayoutError: unknown layout "
                                           "'nowhere-at-all'"):
        ShardedVectorEnv([functools.partial(_make, "nowhere-at-all")], workers=1)
