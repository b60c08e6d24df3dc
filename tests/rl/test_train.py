"""Tests of rl/train.py: learning on the point mass, exact resume, logs and checkpoints."""

import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from rl.ddpg import DDPG
from rl.pointmass import PointMassGoalEnv
from rl.replay import CheckpointError
from rl.train import TrainConfig, evaluate, make_agent_and_buffer, train

TINY = dict(n_cycles=2, n_episodes_per_cycle=2, n_batches=5, batch_size=32, n_eval_episodes=3,
            progress=False)


def tiny_setup(seed=0, **env_kwargs):
    env = PointMassGoalEnv(max_episode_steps=20, **env_kwargs)
    agent, buffer = make_agent_and_buffer(env, seed, capacity=50,
                                          agent_kwargs={"hidden_sizes": (16, 16)})
    return env, agent, buffer


# The kinematic point mass moves 0.1 per step at full action, so the default action penalty
# (1.0, tuned for larger Q gaps per unit action) makes the policy too timid; 0.05 is used here.
@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["future", "next"])
def test_ddpg_her_learns_point_mass_reaching(strategy):
    env = PointMassGoalEnv()
    agent, buffer = make_agent_and_buffer(
        env, 0, capacity=1000,
        agent_kwargs={"hidden_sizes": (64, 64), "action_l2": 0.05},
        buffer_kwargs={"strategy": strategy, "k": 4},
    )
    config = TrainConfig(n_epochs=8, n_cycles=10, n_episodes_per_cycle=2, n_batches=20,
                         batch_size=128, n_eval_episodes=10, seed=0, progress=False)
    train(env, agent, buffer, config)
    test_env = PointMassGoalEnv()
    test_env.reset(seed=1234)  # goals the training never evaluated on
    success, _ = evaluate(test_env, agent, n_episodes=100, max_steps=50)
    assert success >= 0.9


def test_resume_continues_a_run_exactly(tmp_path):
    config = TrainConfig(n_epochs=3, seed=5, **TINY)
    env, agent, buffer = tiny_setup(seed=5)
    full = train(env, agent, buffer, config, checkpoint_dir=tmp_path / "full")

    first = train(*tiny_setup(seed=5), TrainConfig(n_epochs=1, seed=5, **TINY),
                  checkpoint_dir=tmp_path / "split", log_dir=tmp_path / "tb")
    assert first.success_history == full.success_history[:1]
    env2, agent2, buffer2 = tiny_setup(seed=77)  # fresh objects, other generators
    resumed = train(env2, agent2, buffer2, config, checkpoint_dir=tmp_path / "split",
                    log_dir=tmp_path / "tb", resume=tmp_path / "split" / "last.pt")
    events = EventAccumulator(str(tmp_path / "tb")).Reload()
    logged = [e.value for e in events.Scalars("eval/success_rate")]
    np.testing.assert_allclose(logged, full.success_history)  # the first epoch's log is kept

    assert resumed.success_history == full.success_history
    assert (resumed.total_env_steps, resumed.total_episodes) == (full.total_env_steps,
                                                                 full.total_episodes)
    for p, q in zip(agent.actor.parameters(), agent2.actor.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=0)
    np.testing.assert_array_equal(buffer.obs, buffer2.obs)
    assert agent.n_updates == agent2.n_updates == 3 * 2 * 5


def test_logs_scalars_and_checkpoints(tmp_path):
    env, agent, buffer = tiny_setup()
    result = train(env, agent, buffer, TrainConfig(n_epochs=3, **TINY),
                   log_dir=tmp_path / "tb", checkpoint_dir=tmp_path / "ckpt")
    events = EventAccumulator(str(tmp_path / "tb")).Reload()
    tags = set(events.Tags()["scalars"])
    assert {"eval/success_rate", "charts/episode_length", "charts/episodes_per_epoch",
            "charts/SPS", "losses/actor", "losses/critic"} <= tags
    logged = [e.value for e in events.Scalars("eval/success_rate")]
    np.testing.assert_allclose(logged, result.success_history)
    assert [e.value for e in events.Scalars("charts/episodes_per_epoch")] == [4, 4, 4]
    steps = [e.step for e in events.Scalars("eval/success_rate")]
    assert steps[-1] == result.total_env_steps and steps == sorted(steps)
    assert "hyperparameters/text_summary" in events.Tags()["tensors"]
    # training CPU time per epoch's end beside the wall time, both growing, both of 3 epochs
    assert len(result.cpu_history) == len(result.wall_history) == 3
    assert result.cpu_history == sorted(result.cpu_history) and result.cpu_history[0] > 0

    last = DDPG.read_checkpoint(result.last_checkpoint)["extra"]
    best = DDPG.read_checkpoint(result.best_checkpoint)["extra"]
    assert last["epochs_done"] == 3
    assert best["best_success"] == max(result.success_history) == result.best_success
    assert best["epochs_done"] == int(np.argmax(result.success_history)) + 1
    # one generation on disk: last.pt names its replay file, the earlier ones are gone
    assert last["generation"] == 3 and last["replay_file"] == "replay-000003.npz"
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == [
        "best.pt", "last.pt", "replay-000003.npz"]
    assert best["generation"] == last["best_generation"] == best["epochs_done"]
    with pytest.raises(CheckpointError, match="no replay buffer"):
        train(*tiny_setup(), TrainConfig(n_epochs=4, **TINY), resume=result.best_checkpoint)


def test_resume_refuses_a_replay_file_from_another_epoch(tmp_path):
    env, agent, buffer = tiny_setup()
    train(env, agent, buffer, TrainConfig(n_epochs=1, **TINY), checkpoint_dir=tmp_path)
    stale = tmp_path / "stale.pt"
    (tmp_path / "last.pt").rename(stale)
    train(env, agent, buffer, TrainConfig(n_epochs=2, **TINY), checkpoint_dir=tmp_path,
          resume=stale)  # generation 2 replaces generation 1's replay file
    with pytest.raises(CheckpointError, match=r"replay-000001.npz \(generation 1\) is gone.*"
                                              r"replay-000002.npz"):
        train(*tiny_setup(), TrainConfig(n_epochs=3, **TINY), resume=stale)
    # a replay file of another generation under the recorded name is named as such
    (tmp_path / "replay-000002.npz").rename(tmp_path / "replay-000001.npz")
    with pytest.raises(CheckpointError, match="checksum differs|written by another epoch"):
        train(*tiny_setup(), TrainConfig(n_epochs=3, **TINY), resume=stale)


def test_episode_longer_than_the_buffer_is_refused():
    env = PointMassGoalEnv(max_episode_steps=30)
    agent, buffer = make_agent_and_buffer(env, 0, capacity=10, max_episode_steps=10)
    with pytest.raises(ValueError, match="max_episode_steps=10"):
        train(env, agent, buffer, TrainConfig(n_epochs=1, **TINY))


def test_dims_of_env_and_agent_must_match():
    env, agent, buffer = tiny_setup()
    other = PointMassGoalEnv(double_integrator=True)
    with pytest.raises(ValueError, match=r"env dims \(4, 2, 2\)"):
        train(other, agent, buffer, TrainConfig(n_epochs=1, **TINY))


def _state(agent, buffer) -> tuple:
    """Everything a continued run depends on: weights, optimisers, normalisers, generators and
    the stored episodes."""
    from rl.checkpoint import content_digest

    arrays = {name: getattr(buffer, name) for name in buffer._ARRAYS}
    return (content_digest(agent.state_dict()),
            content_digest({**arrays, "pos": buffer.pos, "n": buffer.n_stored_total,
                            "rng": str(buffer.rng.bit_generator.state)}))


@pytest.mark.slow
def test_a_kill_at_any_write_point_leaves_a_run_that_resumes_bitwise(tmp_path):
    from maze.files import SimulatedKill, inject

    config = TrainConfig(n_epochs=2, seed=5, **TINY)
    env, agent, buffer = tiny_setup(seed=5)
    points = tmp_path / "points.txt"
    with inject(f"record={points}"):
        full = train(env, agent, buffer, config, checkpoint_dir=tmp_path / "full")
    written = points.read_text().splitlines()
    names = {line.split()[1] for line in written}
    assert {"replay-000001.npz", "replay-000002.npz", "last.pt", "best.pt"} <= names
    assert len(written) >= 4 * 5  # four points per file, five files at least
    want = _state(agent, buffer)
    best = DDPG.from_checkpoint(full.best_checkpoint).state_dict()
    from rl.checkpoint import content_digest

    for n in range(1, len(written) + 1):
        killed = tmp_path / f"kill{n}"
        with inject(f"crash@{n}"), pytest.raises(SimulatedKill):
            train(*tiny_setup(seed=5), config, checkpoint_dir=killed)
        last = killed / "last.pt"
        env2, agent2, buffer2 = tiny_setup(seed=77)  # other generators: all comes from disk
        if last.is_file():  # killed after the first generation: resume
            assert (killed / DDPG.read_checkpoint(last)["extra"]["replay_file"]).is_file()
            got = train(env2, agent2, buffer2, config, checkpoint_dir=killed / "resumed",
                        resume=last)
        else:  # killed before any generation was complete: start again
            env2, agent2, buffer2 = tiny_setup(seed=5)
            got = train(env2, agent2, buffer2, config, checkpoint_dir=killed / "resumed")
        where = written[n - 1]
        assert got.success_history == full.success_history, where
        assert (got.total_env_steps, got.total_episodes) == (full.total_env_steps,
                                                             full.total_episodes), where
        assert _state(agent2, buffer2) == want, where
        resumed_best = DDPG.from_checkpoint(got.best_checkpoint).state_dict()
        assert content_digest(resumed_best) == content_digest(best), where


def test_a_checkpoint_written_before_generations_still_resumes(tmp_path):
    from rl.checkpoint import write_payload

    config = TrainConfig(n_epochs=2, seed=5, **TINY)
    full = train(*tiny_setup(seed=5), config)
    train(*tiny_setup(seed=5), TrainConfig(n_epochs=1, seed=5, **TINY), checkpoint_dir=tmp_path)
    payload = DDPG.read_checkpoint(tmp_path / "last.pt")
    extra = {k: v for k, v in payload["extra"].items()
             if k not in ("generation", "best_generation")}
    (tmp_path / "replay-000001.npz").rename(tmp_path / "last.replay.npz")
    extra["replay_file"] = "last.replay.npz"  # the layout of the earlier format
    write_payload(tmp_path / "last.pt", {**{k: v for k, v in payload.items()
                                            if k != "checksum"}, "extra": extra})
    got = train(*tiny_setup(seed=77), config, checkpoint_dir=tmp_path / "next",
                resume=tmp_path / "last.pt")
    assert got.success_history == full.success_history
    assert (tmp_path / "next" / "best.pt").is_file()
