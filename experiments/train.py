"""Training entry: ``python -m experiments.train task=<local|flat> [rl=<ddpg|ddpg_reference>]``.

Trains our goal-conditioned DDPG with hindsight replay (:mod:`rl`; reference, section 4.2.4) on a
task of ``configs/task/``:

- ``local``: the low-level skill, short hops in line of sight on ``LabyrinthLocal-v0``, over the
  kinds of layout a plan follower meets (several layouts per run: each episode picks one).
  Training episodes chain a few hops (``chain_hops``) so that later hops start from a moving
  ball; evaluation is the task itself, one hop from rest;
- ``flat``: one policy for a whole maze, start to goal on ``Labyrinth-v0`` (the reference's flat
  baseline, which made no progress; section 5.1).

Writes into the Hydra run directory (``outputs/train/<task>/<time>/``): TensorBoard events
(``tb/``), checkpoints each epoch (``checkpoints/last.pt`` with its replay buffer, and
``checkpoints/best.pt``) and ``result.json`` (config, per-epoch success, a final evaluation of the
best policy, wall time). Actions are held for ``task.action_repeat`` env steps (the agent's
step; TensorBoard's x axis counts these agent steps). ``export=<file.pt>`` also writes a small,
shippable copy of the best policy (networks and normalisers, no optimiser or replay state) with
a ``.json`` beside it; ``resume=<run_dir>/checkpoints/last.pt`` continues a killed run. Curves:
``python -m experiments.report_training <run_dir>``.
"""

from __future__ import annotations

import inspect
import json
import logging
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)


class ConfigError(ValueError):
    """A training config option that no object accepts, or a bad value."""


# --------------------------------------------------------------------------- environments
class MultiLayoutEnv(gym.Env):
    """A goal env that plays each episode on one of several layouts of the same env id.

    All sub-envs share the observation layout (no map in the observation), so one policy serves
    every layout. Each reset draws the layout and the sub-env's seed from this env's own
    ``np_random``, so a run's randomness (and its resumption) depends on this generator alone.

    Args:
        envs: the envs, one per layout (unwrapped goal envs of ``maze.env``); closed with this one.
        weights: relative frequency of each layout; uniform when None.
    """

    metadata = {"render_modes": []}

    def __init__(self, envs: Sequence[gym.Env], weights: Sequence[float] | None = None) -> None:
        super().__init__()
        if not envs:
            raise ValueError("MultiLayoutEnv needs at least one env")
        self.envs = list(envs)
        shapes = {e.observation_space["observation"].shape for e in self.envs}
        if len(shapes) != 1:
            raise ValueError(f"the layouts' observation shapes differ: {sorted(shapes)} (a map in "
                             f"the observation ties a policy to one layout size)")
        w = np.ones(len(self.envs)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(self.envs),) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(
                f"weights must be {len(self.envs)} non-negative numbers, got {weights}")
        self.weights = w / w.sum()
        spaces = [e.observation_space for e in self.envs]

        def union(key: str) -> gym.spaces.Box:
            low = np.min([s[key].low for s in spaces], axis=0)
            high = np.max([s[key].high for s in spaces], axis=0)
            return gym.spaces.Box(low, high, dtype=np.float32)

        self.observation_space = gym.spaces.Dict(
            {k: union(k) for k in ("observation", "achieved_goal", "desired_goal")}
        )
        self.action_space = self.envs[0].action_space
        self.max_steps = max(int(e.unwrapped.max_steps) for e in self.envs)
        self.current = self.envs[0]
        self.index = 0

    @property
    def layout_names(self) -> list[str]:
        return [e.unwrapped.maze.name for e in self.envs]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.index = int(self.np_random.choice(len(self.envs), p=self.weights))
        self.current = self.envs[self.index]
        obs, info = self.current.reset(seed=int(self.np_random.integers(2**31)), options=options)
        return obs, {**info, "layout": self.index}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.current.step(action)
        return obs, reward, terminated, truncated, {**info, "layout": self.index}

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The sparse reward of the layouts (they share tolerance and penalty; see build_env)."""
        return self.envs[0].unwrapped.compute_reward(achieved_goal, desired_goal, info)

    def close(self) -> None:
        for env in self.envs:
            env.close()


class ActionRepeat(gym.Wrapper):
    """Holds each action for ``repeat`` env steps (stopping early when the episode ends).

    The board's actuator and the ball filter out a tilt held for one 10 ms step, so exploration
    noise drawn every step barely moves the ball; held for several steps it does, and the critic
    sees an action's effect. The policy's observation still holds the last four 10 ms steps. A
    controller using such a policy holds its actions as long (``controllers.ddpg``).

    Args:
        env: the goal env.
        repeat: env steps per action (1: no repeat).
    """

    def __init__(self, env: gym.Env, repeat: int) -> None:
        super().__init__(env)
        if int(repeat) != repeat or repeat < 1:
            raise ValueError(f"action_repeat must be a positive integer, got {repeat}")
        self.repeat = int(repeat)
        self.n_env_steps = 0  # env steps taken through this wrapper

    def step(self, action):
        for _ in range(self.repeat):
            obs, reward, terminated, truncated, info = self.env.step(action)
            self.n_env_steps += 1
            if terminated or truncated:
                break
        return obs, reward, terminated, truncated, info


class ChainedHops(gym.Wrapper):
    """Chains ``hops`` short hops into one episode of ``LabyrinthLocal-v0``.

    When the ball reaches a goal that is not the episode's last, a new goal is drawn at a hop's
    distance in clear line of sight of the ball and the episode goes on from the moving ball, as
    a plan follower switches to its next waypoint. A policy trained from rest only never sees a
    ball that arrives at speed; chained hops show it.

    The wrapper owns the current goal: it writes it into ``desired_goal`` and recomputes reward
    (the env's ``compute_reward``), ``is_success``, ``distance`` and termination for it; the env's
    own goal is only the first one. Falls and holes still end the episode. Each hop has
    ``hop_steps`` env steps (build the env with a limit of ``hops * hop_steps``).

    Args:
        env: an unwrapped ``maze.env.LabyrinthLocalEnv``.
        hops: goals per episode.
        hop_steps: env steps allowed per hop (truncation).
    """

    def __init__(self, env: gym.Env, hops: int, hop_steps: int) -> None:
        super().__init__(env)
        if int(hops) != hops or hops < 1:
            raise ValueError(f"chain_hops must be a positive integer, got {hops}")
        self.hops, self.hop_steps = int(hops), int(hop_steps)
        self._hop, self._since = 0, 0
        self.goal = np.zeros(2)

    def reset(self, **kwargs):
        self._hop, self._since = 0, 0
        obs, info = self.env.reset(**kwargs)
        self.goal = np.asarray(obs["desired_goal"], dtype=np.float64).copy()
        return obs, info

    def _next_goal(self, ball: np.ndarray) -> np.ndarray | None:
        base = self.env.unwrapped
        rng = base.np_random
        for _ in range(100):
            angle = rng.uniform(0.0, 2.0 * np.pi)
            dist = rng.uniform(base.min_goal_dist, base.max_goal_dist)
            goal = ball + dist * np.array([np.cos(angle), np.sin(angle)])
            if base.maze.segment_clear(ball, goal, base.clearance):
                return goal
        return None

    def step(self, action):
        base = self.env.unwrapped
        obs, _, _, truncated, info = self.env.step(action)
        self._since += 1
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)
        goal32 = self.goal.astype(np.float32)
        reward = float(base.compute_reward(obs["achieved_goal"], goal32, info))
        distance = float(np.linalg.norm(ball - self.goal))
        failed = bool(info["fell"] or info["hole"])
        success = distance <= base.goal_tolerance and not failed
        info = {**info, "is_success": success, "distance": distance}
        terminated = failed or success
        if success and self._hop < self.hops - 1:
            goal = self._next_goal(ball)
            if goal is not None:
                self._hop, self._since, self.goal = self._hop + 1, 0, goal
                terminated = False
        obs = {**obs, "desired_goal": self.goal.astype(np.float32)}
        if not terminated and self._since >= self.hop_steps:
            truncated = True
        return obs, reward, terminated, truncated and not terminated, info


def agent_steps(task: DictConfig) -> int:
    """Longest training episode in agent steps: ``max_episode_steps`` env steps per hop, times
    ``chain_hops``, over the action repeat."""
    env_steps = int(task.max_episode_steps) * int(task.get("chain_hops") or 1)
    return -(-env_steps // int(task.get("action_repeat") or 1))


def build_layouts(task: DictConfig) -> list:
    """The task's layouts: built-in names (``layouts``) plus seeded ``generated`` ones."""
    from maze import Maze, generate

    out = [Maze.named(str(name)) for name in task.get("layouts") or []]
    for spec in task.get("generated") or []:
        spec = dict(spec)
        unknown = set(spec) - {"kind", "size", "seed", "count"}
        if unknown:
            raise ConfigError(f"task.generated: unknown key(s) {sorted(unknown)}; known: kind, "
                              f"size, seed, count")
        for i in range(int(spec.get("count", 1))):
            size = int(spec["size"])
            out.append(generate(str(spec["kind"]), size, size, seed=int(spec["seed"]) + i))
    if not out:
        raise ConfigError("task: no layouts (give task.layouts and/or task.generated)")
    return out


def build_env(task: DictConfig, evaluation: bool = False) -> gym.Env:
    """The task's env: its env id with ``task.env`` kwargs, over the task's layouts.

    Args:
        task: the ``task`` config.
        evaluation: the evaluation env: single hops, no ``chain_hops`` (the task as defined).
    """
    import maze as _maze  # noqa: F401  (registers the env ids)

    kwargs = _plain(task.get("env"))
    if kwargs.get("collision_penalty") or kwargs.get("success_speed") is not None:
        # Hindsight rewards are recomputed from goals alone (info={}), so a reward or success that
        # needs the step's info would differ between stored and relabelled transitions.
        raise ConfigError("task.env: collision_penalty and success_speed are not supported for "
                          "training with hindsight relabelling (rewards come from goals only)")
    hops = 1 if evaluation else int(task.get("chain_hops") or 1)
    kwargs["max_steps"] = int(task.max_episode_steps) * hops
    envs = [gym.make(str(task.env_id), maze=m, **kwargs).unwrapped for m in build_layouts(task)]
    if hops > 1:
        envs = [ChainedHops(e, hops, int(task.max_episode_steps)) for e in envs]
    env = envs[0] if len(envs) == 1 else MultiLayoutEnv(envs, weights=task.get("weights"))
    repeat = int(task.get("action_repeat") or 1)
    return ActionRepeat(env, repeat) if repeat > 1 else env


# --------------------------------------------------------------------------- config -> objects
def _plain(node) -> dict:
    return {} if node is None else dict(OmegaConf.to_container(node, resolve=True))


def _checked(section: str, values: dict, fn, skip: Sequence[str]) -> dict:
    """``values`` if every key is a keyword of ``fn`` (minus ``skip``), else a ConfigError."""
    params = inspect.signature(fn).parameters
    known = sorted(k for k in params if k not in skip and k != "self")
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ConfigError(f"{section}: unknown option(s) {unknown}; known: {', '.join(known)}")
    return values


def agent_kwargs(rl: DictConfig) -> dict[str, Any]:
    """Keyword arguments of :class:`rl.DDPG` from the ``rl.agent`` section."""
    from rl import DDPG

    kw = _checked("rl.agent", _plain(rl.agent), DDPG.__init__,
                  ("obs_dim", "goal_dim", "action_dim", "rng"))
    if "hidden_sizes" in kw:
        kw["hidden_sizes"] = tuple(int(h) for h in kw["hidden_sizes"])
    return kw


def buffer_kwargs(rl: DictConfig) -> tuple[int, dict[str, Any]]:
    """``(capacity, kwargs)`` of :class:`rl.HerReplayBuffer` from the ``rl.replay`` section."""
    from rl import HerReplayBuffer

    kw = _checked("rl.replay", _plain(rl.replay), HerReplayBuffer.__init__,
                  ("max_episode_steps", "obs_dim", "goal_dim", "action_dim", "compute_reward",
                   "rng"))
    if "capacity" not in kw:
        raise ConfigError("rl.replay.capacity (episodes) is required")
    return int(kw.pop("capacity")), kw


def train_config(cfg: DictConfig):
    """The :class:`rl.TrainConfig` of a composed ``train`` config."""
    from rl import TrainConfig

    values = {**_plain(cfg.task.budget), **_plain(cfg.rl.schedule)}
    values.update(seed=cfg.seed, num_threads=cfg.num_threads, progress=bool(cfg.progress))
    _checked("task.budget / rl.schedule", values, TrainConfig, ())
    return TrainConfig(**values)


# --------------------------------------------------------------------------- evaluation, export
def final_evaluation(agent, env: gym.Env, n_episodes: int, max_steps: int,
                     seed: int) -> dict[str, Any]:
    """Deterministic episodes of ``agent`` on ``env`` (at most ``max_steps`` agent steps each):
    success rate, lengths in agent steps, success per layout."""
    from rl.train import rollout

    env.reset(seed=seed)
    base = env.unwrapped
    success, lengths, layouts = [], [], []
    for _ in range(n_episodes):
        ep = rollout(env, agent, True, max_steps)
        success.append(bool(ep["success"]))
        lengths.append(len(ep["action"]))
        layouts.append(getattr(base, "index", 0))
    success_a, lengths_a = np.asarray(success), np.asarray(lengths)
    names = base.layout_names if isinstance(base, MultiLayoutEnv) else [base.maze.name]
    per_layout = {name: float(success_a[np.asarray(layouts) == i].mean())
                  for i, name in enumerate(names) if np.any(np.asarray(layouts) == i)}
    ok = lengths_a[success_a]
    return {
        "episodes": n_episodes,
        "success_rate": float(success_a.mean()) if n_episodes else float("nan"),
        "mean_length_steps": float(lengths_a.mean()) if n_episodes else float("nan"),
        "median_steps_to_success": float(np.median(ok)) if len(ok) else None,
        "success_by_layout": per_layout,
    }


def export_policy(best: Path, path: Path, info: dict[str, Any], action_repeat: int = 1) -> Path:
    """Writes a shippable copy of checkpoint ``best`` to ``path`` and ``info`` to ``.json``.

    The copy keeps networks, target networks and normalisers and drops the optimiser moments, so
    it is about half the size; it loads with ``rl.DDPG.from_checkpoint``. Its ``extra`` records
    ``action_repeat`` (env steps per action), which the ``ddpg`` controller follows.
    """
    from rl import DDPG

    agent = DDPG.from_checkpoint(best, rng=np.random.default_rng(0))
    fresh = DDPG(**agent.config(), rng=np.random.default_rng(0))
    state = agent.state_dict()
    state["actor_optim"] = fresh.actor_optim.state_dict()
    state["critic_optim"] = fresh.critic_optim.state_dict()
    fresh.load_state_dict(state)
    path.parent.mkdir(parents=True, exist_ok=True)
    final = info.get("final_evaluation") or {}
    fresh.save(path, extra={"source": str(best), "action_repeat": int(action_repeat),
                            "final_success_rate": final.get("success_rate")})
    path.with_suffix(".json").write_text(json.dumps(info, indent=2, default=_json_default) + "\n")
    return path


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray | tuple):
        return list(value)
    return str(value)


# --------------------------------------------------------------------------- the run
def run_training(cfg: DictConfig, out_dir: str | Path, command: str | None = None
                 ) -> dict[str, Any]:
    """Trains as ``cfg`` says; writes events, checkpoints and ``result.json`` into ``out_dir``.

    Args:
        cfg: a composed ``train`` config.
        out_dir: the run directory.
        command: the command line that started the run (recorded in ``result.json``).

    Returns:
        The ``result.json`` content.
    """
    import torch

    from rl import DDPG, make_agent_and_buffer, train

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = train_config(cfg)
    agent_kw = agent_kwargs(cfg.rl)
    capacity, replay_kw = buffer_kwargs(cfg.rl)
    T = agent_steps(cfg.task)
    env, eval_env = build_env(cfg.task), build_env(cfg.task, evaluation=True)
    try:
        seed = int(cfg.seed) if cfg.seed is not None else None
        agent, buffer = make_agent_and_buffer(env, seed, capacity=capacity, max_episode_steps=T,
                                              agent_kwargs=agent_kw, buffer_kwargs=replay_kw)
        resume = cfg.get("resume")
        if resume:
            resume = hydra.utils.to_absolute_path(str(resume))
        t0 = time.perf_counter()
        result = train(env, agent, buffer, config, eval_env=eval_env, log_dir=out / "tb",
                       checkpoint_dir=out / "checkpoints", resume=resume)
        wall = time.perf_counter() - t0
        n_final = int(cfg.final_eval_episodes)
        final = None
        if result.best_checkpoint is not None and result.best_checkpoint.is_file() and n_final:
            threads = torch.get_num_threads()
            if config.num_threads is not None:
                torch.set_num_threads(config.num_threads)
            best = DDPG.from_checkpoint(result.best_checkpoint, rng=np.random.default_rng(0))
            final = final_evaluation(best, eval_env, n_final, T, seed=(seed or 0) + 1000)
            torch.set_num_threads(threads)
    finally:
        env.close()
        eval_env.close()
    per_epoch = config.n_cycles * config.n_episodes_per_cycle
    info = {
        "task": str(cfg.task.name),
        "command": command,
        "config": OmegaConf.to_container(cfg, resolve=True),
        "wall_time_s": wall,
        "resumed_from": resume or None,
        "action_repeat": int(cfg.task.get("action_repeat") or 1),
        "total_agent_steps": result.total_env_steps,
        "total_episodes": result.total_episodes,
        "success_per_epoch": [
            {"epoch": i + 1, "episodes": (i + 1) * per_epoch, "success_rate": s}
            for i, s in enumerate(result.success_history)
        ],
        "best_success": result.best_success,
        "episodes_to_90": next((r["episodes"] for r in _curve(result, per_epoch)
                                if r["success_rate"] >= 0.9), None),
        "final_evaluation": final,
        "agent": agent.config(),
        "replay": buffer.config(),
        "machine": {"python": sys.version.split()[0], "torch": torch.__version__,
                    "platform": platform.platform(), "torch_threads": config.num_threads},
    }
    (out / "result.json").write_text(json.dumps(info, indent=2, default=_json_default) + "\n")
    if cfg.get("export") and final is not None:
        path = Path(hydra.utils.to_absolute_path(str(cfg.export)))
        export_policy(result.best_checkpoint, path, info,
                      action_repeat=int(cfg.task.get("action_repeat") or 1))
        log.info("exported the best policy to %s", path)
    return info


def _curve(result, per_epoch: int) -> list[dict]:
    return [{"episodes": (i + 1) * per_epoch, "success_rate": s}
            for i, s in enumerate(result.success_history)]


@hydra.main(version_base="1.3", config_path="../configs", config_name="train")
def main(cfg: DictConfig) -> float:
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    command = " ".join(["python -m experiments.train", *hc.overrides.task])
    info = run_training(cfg, hc.runtime.output_dir, command=command)
    final = info["final_evaluation"]
    print(f"{info['task']}: {info['total_episodes']} episodes, {info['total_agent_steps']} agent "
          f"steps of {info['action_repeat']} env steps "
          f"in {info['wall_time_s']:.0f} s; best epoch success {info['best_success']:.2f}"
          + (f"; final success {final['success_rate']:.3f} over {final['episodes']} episodes"
             if final else ""))
    print(f"curves: python -m experiments.report_training {hc.runtime.output_dir}")
    return float(info["best_success"])


if __name__ == "__main__":
    main()
