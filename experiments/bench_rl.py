"""Benchmark of training throughput: ``python -m experiments.bench rl [--episodes N] [overrides]``.

On the training env of a task (``configs/task/``, default ``local``) and the agent of
``configs/rl/``, measured in the same run:

- bare env stepping with uniformly random actions (the baseline, resets included);
- policy rollouts (the actor chooses every action, exploration on, no learning);
- training (:func:`rl.train`: rollouts, replay storage, normaliser updates and the config's
  gradient steps, no evaluation), in env steps per wall-clock second (the ``charts/SPS`` of a run)
  and gradient updates per second;

and prints each as a ratio to the baseline. Extra arguments are Hydra overrides of the ``train``
config, e.g. ``task=flat`` or ``task.budget.n_batches=80``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
            return compose(config_name="train", overrides=overrides)
    finally:
        GlobalHydra.instance().clear()


def random_steps(env, n_steps: int, rng: np.random.Generator) -> float:
    """Steps per second of ``env`` under uniform random actions (resets included)."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, size=2))
        if terminated or truncated:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    import torch

    from experiments.train import agent_kwargs, buffer_kwargs, build_env, train_config
    from rl import make_agent_and_buffer, train
    from rl.train import rollout

    parser = argparse.ArgumentParser(prog="python -m experiments.bench rl")
    parser.add_argument("--episodes", type=int, default=40, help="training episodes timed")
    parser.add_argument("--steps", type=int, default=4000, help="random-action steps timed")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides of configs/train.yaml")
    args = parser.parse_args(argv)

    cfg = _compose(list(args.overrides))
    config = train_config(cfg)
    per_cycle = config.n_episodes_per_cycle
    config.n_cycles = max(1, args.episodes // per_cycle)
    config.n_epochs, config.n_eval_episodes, config.progress = 1, 0, False
    capacity, replay_kw = buffer_kwargs(cfg.rl)
    T = int(cfg.task.max_episode_steps)
    env = build_env(cfg.task)
    threads = torch.get_num_threads()
    if config.num_threads is not None:
        torch.set_num_threads(config.num_threads)
    try:
        agent, buffer = make_agent_and_buffer(env, 0, capacity=capacity, max_episode_steps=T,
                                              agent_kwargs=agent_kwargs(cfg.rl),
                                              buffer_kwargs=replay_kw)
        base = random_steps(env, args.steps, np.random.default_rng(0))
        t0, n = time.perf_counter(), 0
        while n < args.steps:
            n += len(rollout(env, agent, False, T)["action"])
        policy = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        result = train(env, agent, buffer, config)
        wall = time.perf_counter() - t0
    finally:
        torch.set_num_threads(threads)
        env.close()
    sps = result.total_env_steps / wall
    updates = agent.n_updates / wall
    print(f"rl benchmark: task {cfg.task.name} ({cfg.task.env_id}), nets "
          f"{list(agent.hidden_sizes)}, batch {config.batch_size}, {config.n_batches} updates per "
          f"cycle of {per_cycle} episodes, torch threads {config.num_threads}")
    head = f"{'what':<34} {'steps/s':>9} {'ratio':>6}"
    print(head)
    print("-" * len(head))
    print(f"{'env, random actions (baseline)':<34} {base:9.0f} {1.0:6.2f}")
    print(f"{'env, policy actions (no learning)':<34} {policy:9.0f} {policy / base:6.2f}")
    print(f"{'training (updates included)':<34} {sps:9.0f} {sps / base:6.2f}")
    print(f"training: {result.total_episodes} episodes, {result.total_env_steps} env steps, "
          f"{agent.n_updates} updates ({updates:.0f} updates/s, "
          f"{agent.n_updates / max(result.total_env_steps, 1):.2f} per env step) in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
