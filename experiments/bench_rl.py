"""Benchmark of training throughput: ``python -m experiments.bench rl [--episodes N] [overrides]``.

On the training env of a task (``configs/task/``, default ``local``) and the agent of
``configs/rl/``, measured in the same run:

- bare env stepping with uniformly random actions, a new one every 10 ms env step (the
  baseline, resets included);
- policy rollouts (the actor chooses every action, exploration on, no learning);
- training (:func:`rl.train`: rollouts, replay storage, normaliser updates and the config's
  gradient steps, no evaluation), and gradient updates per second;

all in env steps (10 ms of simulated time) per wall-clock second; with ``task.action_repeat``
an agent step is several env steps (``charts/SPS`` of a run counts agent steps);

and prints each as a ratio to the baseline. Extra arguments are Hydra overrides of the ``train``
config, e.g. ``task=flat`` or ``task.budget.n_batches=80``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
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


def env_steps(env) -> int | None:
    """Env steps taken through the action repeat wrapper of ``env`` (None without one)."""
    from maze.wrappers import ActionRepeat

    while isinstance(env, gym.Wrapper):
        if isinstance(env, ActionRepeat):
            return env.n_env_steps
        env = env.env
    return None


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

    from experiments.train import agent_kwargs, agent_steps, buffer_kwargs, build_env, train_config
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
    T = agent_steps(cfg.task)
    env = build_env(cfg.task)
    threads = torch.get_num_threads()
    if config.num_threads is not None:
        torch.set_num_threads(config.num_threads)
    try:
        agent, buffer = make_agent_and_buffer(env, 0, capacity=capacity, max_episode_steps=T,
                                              agent_kwargs=agent_kwargs(cfg.rl),
                                              buffer_kwargs=replay_kw)
        base = random_steps(env.unwrapped, args.steps, np.random.default_rng(0))
        repeat = int(cfg.task.get("action_repeat") or 1)
        t0, n, before = time.perf_counter(), 0, env_steps(env)
        while n < args.steps:
            n += len(rollout(env, agent, False, T)["action"]) * repeat
        wall = time.perf_counter() - t0
        policy = (env_steps(env) - before if before is not None else n) / wall
        t0, before = time.perf_counter(), env_steps(env)
        result = train(env, agent, buffer, config)
        wall = time.perf_counter() - t0
        n_env = env_steps(env) - before if before is not None else result.total_env_steps
    finally:
        torch.set_num_threads(threads)
        env.close()
    sps = n_env / wall
    updates = agent.n_updates / wall
    print(f"rl benchmark: task {cfg.task.name} ({cfg.task.env_id}), nets "
          f"{list(agent.hidden_sizes)}, batch {config.batch_size}, {config.n_batches} updates per "
          f"cycle of {per_cycle} episodes, action repeat {repeat}, torch threads "
          f"{config.num_threads}")
    head = f"{'what':<34} {'steps/s':>9} {'ratio':>6}"
    print(head)
    print("-" * len(head))
    print(f"{'env, random actions (baseline)':<34} {base:9.0f} {1.0:6.2f}")
    print(f"{'env, policy actions (no learning)':<34} {policy:9.0f} {policy / base:6.2f}")
    print(f"{'training (updates included)':<34} {sps:9.0f} {sps / base:6.2f}")
    print(f"training: {result.total_episodes} episodes, {n_env} env steps "
          f"({result.total_env_steps} agent steps), {agent.n_updates} updates "
          f"({updates:.0f} updates/s, {agent.n_updates / max(result.total_env_steps, 1):.2f} per "
          f"agent step) in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
