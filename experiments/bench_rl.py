"""Benchmark of training: ``python -m experiments.bench rl [--peer sb3] [options] [overrides]``.

On the training env of a task (``configs/task/``, default ``local_vel``: velocity goals on any
board) and the agent of ``configs/rl/`` (default ``ddpg_vel`` with ``local_vel``), measured in
the same run:

1. **Throughput**, in env steps (10 ms of simulated time) per wall-clock second: plain env
   stepping with random actions (the baseline), ``N`` envs behind Gymnasium's vector API in
   one process (``SyncVectorEnv``) and in a worker process each (``AsyncVectorEnv``), and
   training (collection, replay, normalisers and gradient steps) the way the shipped position
   policy was trained (one env, ``task=local``'s schedule) and with the task's own collection
   from ``N`` envs and its schedule; each as a ratio to the baseline.
2. **Wall time to 90 %** on the task: today's trainer (one env, 2 episodes then 40 updates of
   256 a cycle, the raw observation as network input: how the shipped position policy was
   trained) against ours (``N`` envs, the task's schedule, the config's input features), both
   stopping at the first evaluation of at least 90 % (or at ``--max-episodes``), evaluation
   time excluded (``--no-target`` skips it).
3. With ``--peer sb3``: Stable-Baselines3's DDPG + HER and TD3 + HER trained on exactly the
   same task (the same env, the same action repeat, chained hops and layouts; the same budget
   in agent steps as ours; the same evaluation episodes) after ours, one after the other, with
   success against training wall time for all three. ``--peer-budget wall`` gives each SB3
   algorithm ours' training wall time instead (evaluations excluded; evaluated at ours'
   evaluation times and at its end), with the agent steps and CPU seconds each reached and the
   load: a budget that no other machine or load reproduces. SB3 is an optional extra: ``pip
   install -e .[bench]``.

4. With ``--suite`` (instead of 1-3): the learned low level behind the ``convex`` planner on the
   generalisation suite (``maze.suite``: layouts never used in training), one episode per layout
   from its start to its goal, per family: success, falls, median arrival speed (the ball's
   speed when it first comes within 1 cm of the goal), wall hits per episode and median time to
   goal, next to the ``mpc`` controller on the same episodes (``--checkpoint`` picks the policy,
   ``--quick`` the suite's quick subset, ``--families`` some families; ``--save`` writes the
   episodes as JSON and ``--combine a.json b.json ...`` prints the table of saved ones, so the
   families can run in parallel processes).

5. With ``--ablations <sweep_dir>`` (instead of 1-4): the table of the learned low level's
   ablation sweep (``python -m experiments.train -m +sweep=learned``): per variant (observation,
   demonstrations, residual) the last evaluation's success of each seed, mean and spread, the
   teacher's success on the same task, and CPU / wall time per run; ``--docs <page.md>``
   writes it between the page's ``<!-- learned-ablations:start -->`` / ``:end -->`` markers.

Extra arguments are Hydra overrides of the ``train`` config, e.g. ``task=local``.
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from rl.sb3 import SB3_EXTRA, import_sb3  # noqa: F401  (the SB3 glue, shared with examples)

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TARGET = 0.9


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
    """Steps per second of one env under uniform random actions (resets included)."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, size=2))
        if terminated or truncated:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


def _workers(venv) -> list:
    """The worker processes of a vector env (none for one stepped in this process)."""
    procs = getattr(venv, "processes", None) or getattr(venv, "_procs", None) or []
    return [p.pid for p in procs]


def _cpu(pids: list[int]) -> float:
    """CPU seconds used so far by this process and ``pids`` (psutil; this process alone
    without it)."""
    total = time.process_time()
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil comes with ipykernel
        return total
    for pid in pids:
        try:
            t = psutil.Process(pid).cpu_times()
            total += t.user + t.system
        except psutil.Error:
            pass
    return total


def random_vector_steps(venv, n_steps: int, rng: np.random.Generator,
                        cpu: dict | None = None) -> float:
    """Env steps per second of a vector env (all its envs) under random actions; with ``cpu``
    a dict, ``cpu["per_step"]`` gets the CPU seconds per env step of this process and the
    vector env's workers together."""
    venv.reset(seed=0)
    n = venv.num_envs
    pids = _workers(venv)
    c0, t0 = _cpu(pids), time.perf_counter()
    for _ in range(max(1, n_steps // n)):
        venv.step(rng.uniform(-1.0, 1.0, size=(n, 2)))
    wall, steps = time.perf_counter() - t0, max(1, n_steps // n) * n
    if cpu is not None:
        cpu["per_step"] = (_cpu(pids) - c0) / steps
    return steps / wall


def _unrepeated(task):
    """The task without action repeat and chained hops (one 10 ms step per env step)."""
    from omegaconf import OmegaConf

    plain = OmegaConf.to_container(task, resolve=True)
    plain.update(action_repeat=1, chain_hops=1, n_envs=1)
    return OmegaConf.create(plain)


def _vector(task, n: int, mode: str):
    from omegaconf import OmegaConf

    from experiments.training import build_vector_env

    plain = OmegaConf.to_container(task, resolve=True)
    plain.update(action_repeat=1, chain_hops=1, n_envs=n, vector=mode)
    return build_vector_env(OmegaConf.create(plain))


def _setup(cfg, seed: int = 0):
    """(train env, eval env, agent, buffer, TrainConfig, max agent steps) of a config."""
    from experiments.training import (
        agent_kwargs,
        agent_steps,
        buffer_kwargs,
        build_env,
        build_vector_env,
        train_config,
    )
    from rl import make_agent_and_buffer

    config = train_config(cfg)
    config.progress = False
    capacity, replay_kw = buffer_kwargs(cfg.rl)
    T = agent_steps(cfg.task)
    env, eval_env = build_vector_env(cfg.task), build_env(cfg.task, evaluation=True)
    agent, buffer = make_agent_and_buffer(env, seed, capacity=capacity, max_episode_steps=T,
                                          agent_kwargs=agent_kwargs(cfg.rl),
                                          buffer_kwargs=replay_kw)
    return env, eval_env, agent, buffer, config, T


def todays_schedule(overrides: list[str]):
    """The config of today's trainer on the same task: one env, 2 episodes then 40 updates of
    256 per cycle (``task=local``'s schedule), 25 cycles an epoch, raw network inputs."""
    cfg = _compose(overrides)
    cfg.rl.agent.features = "raw"
    cfg.task.n_envs = 1
    cfg.task.budget.n_cycles = 25
    cfg.task.budget.n_episodes_per_cycle = 2
    cfg.task.budget.n_batches = 40
    cfg.rl.schedule.batch_size = 256
    return cfg


def _train_throughput(cfg, n_episodes: int) -> dict:
    """Env steps per second of training (no evaluation) for about ``n_episodes`` episodes."""
    from rl import train

    env, eval_env, agent, buffer, config, _ = _setup(cfg)
    per_cycle = config.n_episodes_per_cycle
    config.n_cycles = max(1, n_episodes // per_cycle)
    config.n_epochs, config.n_eval_episodes = 1, 0
    repeat = int(cfg.task.get("action_repeat") or 1)
    try:
        t0 = time.perf_counter()
        result = train(env, agent, buffer, config)
        wall = time.perf_counter() - t0
    finally:
        env.close()
        eval_env.close()
    n_env = result.total_env_steps * repeat  # agent steps x repeat (episode ends cut a few)
    return {"sps": n_env / wall, "updates": agent.n_updates / wall, "episodes":
            result.total_episodes, "agent_steps": result.total_env_steps, "wall": wall,
            "n_updates": agent.n_updates}


def _to_target(cfg, max_episodes: int, target: float, seed: int = 0,
               final_episodes: int = 0) -> dict:
    """Trains until an evaluation reaches ``target`` (or ``max_episodes``): wall time
    (evaluations excluded), episodes and agent steps at the target, and with
    ``final_episodes`` the success of the policy trained then over that many deterministic
    episodes (seeded apart from training's)."""
    from rl import final_evaluation, train

    cfg = copy.deepcopy(cfg)
    cfg.seed = int(seed)
    env, eval_env, agent, buffer, config, T = _setup(cfg, seed)
    per_epoch = config.n_cycles * config.n_episodes_per_cycle
    config.n_epochs = max(1, -(-max_episodes // per_epoch))
    config.target_success = target
    config.seed = int(seed)
    final = None
    try:
        result = train(env, agent, buffer, config, eval_env=eval_env)
        if final_episodes:
            final = final_evaluation(agent, eval_env, final_episodes, T, seed=10_000 + seed)
    finally:
        env.close()
        eval_env.close()
    hit = next((i for i, s in enumerate(result.success_history) if s >= target), None)
    return {"result": result, "seed": int(seed),
            "wall": result.wall_history[hit] if hit is not None else None,
            "episodes": result.episodes_history[hit] if hit is not None else None,
            "steps": result.steps_history[hit] if hit is not None else None,
            "best": max(result.success_history), "total_wall": result.wall_history[-1],
            "total_episodes": result.total_episodes,
            "final": final["success_rate"] if final else None}


def seeds_table(runs: list[dict], label: str) -> list:
    """Per-seed lines and the headline of training runs over seeds: the trained policy's
    success and the time to the target, each as IQM with a stratified-bootstrap 95 % interval
    across seeds (:mod:`experiments.stats`; a seed that never reached the target counts as
    not reached, its time left out). Prints; returns the benchmark's targets."""
    from experiments import stats
    from experiments.evaluation import Target, fmt

    print(f"{'seed':>4} {'wall s to 90%':>13} {'episodes':>8} {'agent steps':>11} "
          f"{'best eval':>9} {'final':>6}")
    for r in runs:
        print(f"{r['seed']:>4} {fmt(r['wall'], '.1f'):>13} {fmt(r['episodes'], 'd'):>8} "
              f"{fmt(r['steps'], 'd'):>11} {r['best']:>9.0%} {fmt(r['final'], '.0%'):>6}")
    nan = float("nan")
    success = stats.interval([[r["final"] if r["final"] is not None else r["best"]]
                              for r in runs])
    wall = stats.interval([[r["wall"] if r["wall"] is not None else nan] for r in runs])
    steps = stats.interval([[r["steps"] if r["steps"] is not None else nan] for r in runs])
    reached = sum(r["wall"] is not None for r in runs)
    print(f"{label} over {len(runs)} seeds (IQM [95 % CI], stratified bootstrap): success of "
          f"the trained policy {success.format(percent=True)}; reached {TARGET:.0%} in "
          f"{reached}/{len(runs)}: wall time {wall.format('.0f')} s, agent steps "
          f"{steps.format('.0f')}")
    return [Target(f"{label}: trained policy's success IQM >= {TARGET:.0%} over "
                   f"{len(runs)} seeds", success.value >= TARGET, success.format(percent=True)),
            Target(f"{label}: >= 5 training seeds", len(runs) >= 5, str(len(runs)))]


# --------------------------------------------------------------------------- SB3 side by side
WALL_STEP_CAP = 20  # a wall budget's bound in agent steps, times ours (it sizes SB3's replay)


@dataclass
class PeerRun:
    """What one training of the side by side recorded (:func:`train_sb3`, and ours).

    Attributes:
        history: ``(training wall s, agent steps, success)`` of each evaluation.
        agent_steps: agent steps taken.
        wall_s: training wall time (s, evaluations excluded) at the end.
        cpu_s: training CPU time (s, ``time.process_time``, evaluations excluded) at the end.
        stop: why training ended: ``"steps"`` (the budget in agent steps), ``"wall budget"``
            (the callback stopped it) or ``"step cap"`` (a wall budget's bound in agent steps,
            :data:`WALL_STEP_CAP` times ours, came first).
        wall_before_stop: with a wall budget, the training wall time (s) at the step before
            the last one: below the budget when the callback stopped at the first step past it.
        load: ``os.getloadavg()`` at the end (None where there is none).
    """

    history: list[tuple[float, int, float]] = field(default_factory=list)
    agent_steps: int = 0
    wall_s: float = 0.0
    cpu_s: float = 0.0
    stop: str | None = None
    wall_before_stop: float | None = None
    load: tuple[float, float, float] | None = None


class _EvalCallback:
    """Evaluates an SB3 model during training on ``eval_env`` (deterministic, the same
    episodes as ours) and records a :class:`PeerRun` in ``run``; its training wall and CPU
    times exclude the evaluations.

    Two schedules: every ``every`` agent steps (SB3's ``total_timesteps`` is the budget), or,
    with ``wall_budget`` (s), at the training wall times ``marks`` (s; those below the budget)
    and once more at the first step whose training wall time reaches ``wall_budget``, where
    ``_on_step`` returns False, which ends ``learn`` before that step's gradient update.
    """

    def __init__(self, eval_env, n_episodes: int, seed: int, every: int | None = None,
                 wall_budget: float | None = None, marks: Sequence[float] = ()) -> None:
        from stable_baselines3.common.callbacks import BaseCallback

        if (every is None) == (wall_budget is None):
            raise ValueError("_EvalCallback takes one of every (agent steps) and wall_budget "
                             f"(s); got every={every}, wall_budget={wall_budget}")
        self.eval_env, self.n_episodes, self.seed = eval_env, n_episodes, seed
        self.run = PeerRun()
        self.marks = sorted(m for m in marks if wall_budget is None or m < wall_budget)
        self.t0 = self.c0 = self.excluded = self.excluded_cpu = 0.0
        outer = self

        class Callback(BaseCallback):
            def _on_training_start(self) -> None:
                outer.t0, outer.c0 = time.perf_counter(), time.process_time()

            def _on_step(self) -> bool:
                if wall_budget is None:
                    if self.num_timesteps % every == 0:
                        outer.evaluate(self.model, outer.train_wall(), self.num_timesteps)
                    return True
                wall = outer.train_wall()
                if wall >= wall_budget:
                    outer.evaluate(self.model, wall, self.num_timesteps)
                    outer.run.stop = "wall budget"
                    return False
                if outer.marks and wall >= outer.marks[0]:
                    outer.evaluate(self.model, wall, self.num_timesteps)
                    outer.marks = [m for m in outer.marks if m > wall]
                outer.run.wall_before_stop = wall
                return True

            def _on_training_end(self) -> None:
                outer.finish(self.model, self.num_timesteps, wall_budget is not None)

        self.callback = Callback()

    def train_wall(self) -> float:
        """Training wall time (s) since the start, evaluations excluded."""
        return time.perf_counter() - self.t0 - self.excluded

    def evaluate(self, model, wall: float, steps: int) -> None:
        """Evaluates ``model`` and records the result at ``wall`` (s) and ``steps``; the
        evaluation's wall and CPU time are excluded from training's."""
        t, c = time.perf_counter(), time.process_time()
        success = evaluate_sb3(model, self.eval_env, self.n_episodes, self.seed)
        self.excluded += time.perf_counter() - t
        self.excluded_cpu += time.process_time() - c
        self.run.history.append((wall, steps, success))

    def finish(self, model, steps: int, wall_budget: bool) -> None:
        """Fills in ``run`` when ``learn`` ends (a wall budget's step cap evaluated too)."""
        run = self.run
        if run.stop is None:
            run.stop = "step cap" if wall_budget else "steps"
            if wall_budget:
                self.evaluate(model, self.train_wall(), steps)
        run.agent_steps = steps
        run.wall_s = run.history[-1][0] if run.stop == "wall budget" else self.train_wall()
        run.cpu_s = time.process_time() - self.c0 - self.excluded_cpu
        run.load = os.getloadavg() if hasattr(os, "getloadavg") else None


def evaluate_sb3(model, env, n_episodes: int, seed: int) -> float:
    """Success rate of an SB3 model's deterministic policy over ``n_episodes`` of ``env``
    (reset with ``seed`` first, so every algorithm meets the same episodes)."""
    env.reset(seed=seed)
    wins = 0
    for _ in range(n_episodes):
        obs, _ = env.reset()
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                wins += bool(info.get("is_success", False))
                break
    return wins / max(n_episodes, 1)


def prefill_sb3(model, episodes) -> int:
    """Adds demonstration episodes (:mod:`rl.demos`) to an SB3 model's HER replay buffer, one
    transition at a time as SB3's own collection does (the same observation, goal, action and
    reward; the last step of each episode done); returns the transitions added."""
    n = 0
    for ep in episodes:
        L = len(ep["action"])
        for t in range(L):
            last = t == L - 1
            obs = {"observation": ep["obs"][t][None], "achieved_goal": ep["achieved_goal"][t][None],
                   "desired_goal": ep["desired_goal"][t][None]}
            nxt = {"observation": ep["obs"][t + 1][None],
                   "achieved_goal": ep["achieved_goal"][t + 1][None],
                   "desired_goal": ep["desired_goal"][t][None]}
            done = bool(last)
            info = {"TimeLimit.truncated": bool(last and not ep["terminated"][t])}
            model.replay_buffer.add(obs, nxt, ep["action"][t][None],
                                    np.array([ep["reward"][t]], dtype=np.float32),
                                    np.array([done]), [info])
            n += 1
    return n


def train_sb3(algo: str, cfg, total_steps: int, every: int | None, n_eval: int, seed: int = 0,
              demos=None, wall_budget: float | None = None,
              marks: Sequence[float] = ()) -> PeerRun:
    """Trains SB3's ``algo`` (``DDPG`` or ``TD3``) with its HER replay buffer on the task's env
    (one env: the same wrappers, action repeat and layouts as ours) for ``total_steps`` agent
    steps, evaluated every ``every`` agent steps; or, with ``wall_budget`` (s), until its
    training wall time (evaluations excluded) reaches ``wall_budget``, evaluated at the
    training wall times ``marks`` (s) and at the end (``every`` unused; ``total_steps``, ours,
    then only sets when learning starts and a bound of :data:`WALL_STEP_CAP` times it).

    The settings follow ours where both have them (network 256 x 256, learning rate, gamma,
    tau, batch 256, Gaussian noise, HER future with k = 4) and are SB3's own otherwise (one
    update per agent step, no input normalisation). ``demos`` (episodes of :mod:`rl.demos`)
    are put into its replay buffer before it learns: the demonstrations budget of ours, as
    pre-filled replay (SB3 has no BC loss); the buffer holds them and every step of the budget
    (none overwritten).

    Returns:
        The :class:`PeerRun`: evaluations, agent steps, training wall and CPU time, why it
        stopped.
    """
    sb3 = import_sb3()
    import torch
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    from experiments.training import agent_steps, build_env

    agent_cfg, replay_cfg = cfg.rl.agent, cfg.rl.replay
    # HER samples only whole episodes: learning waits for the first one to end
    starts = max(min(1000, total_steps // 10), agent_steps(cfg.task))
    steps = total_steps if wall_budget is None else WALL_STEP_CAP * max(total_steps, 1)
    n_demo = sum(len(ep["action"]) for ep in demos) if demos else 0
    env = build_env(cfg.task)
    eval_env = build_env(cfg.task, evaluation=True)
    env.reset(seed=seed)
    cls = {"DDPG": sb3.DDPG, "TD3": sb3.TD3}[algo]
    noise = NormalActionNoise(np.zeros(2), float(agent_cfg.noise_std) * np.ones(2))
    threads = torch.get_num_threads()
    torch.set_num_threads(int(cfg.num_threads or 1))
    try:
        model = cls(
            "MultiInputPolicy", env, seed=seed, verbose=0, device="cpu",
            learning_rate=float(agent_cfg.actor_lr), gamma=float(agent_cfg.gamma),
            tau=float(agent_cfg.tau), batch_size=int(cfg.rl.schedule.batch_size),
            buffer_size=max(steps, 1000) + n_demo,
            learning_starts=starts,
            action_noise=noise, policy_kwargs={"net_arch": list(agent_cfg.hidden_sizes)},
            replay_buffer_class=HerReplayBuffer,
            replay_buffer_kwargs={"n_sampled_goal": int(replay_cfg.k),
                                  "goal_selection_strategy": "future"})
        if demos:
            prefill_sb3(model, demos)
        cb = (_EvalCallback(eval_env, n_eval, seed + 1, every=every) if wall_budget is None
              else _EvalCallback(eval_env, n_eval, seed + 1, wall_budget=wall_budget,
                                 marks=marks))
        model.learn(total_timesteps=steps, callback=cb.callback)
    finally:
        torch.set_num_threads(threads)
        env.close()
        eval_env.close()
    return cb.run


def _first(history: list[tuple[float, int, float]], target: float):
    return next((h for h in history if h[2] >= target), None)


def _print_curves(rows: dict[str, list[tuple[float, int, float]]]) -> None:
    print(f"{'algorithm':<14} {'agent steps':>11} {'wall s':>8} {'success':>8}")
    for name, hist in rows.items():
        for wall, steps, success in hist:
            print(f"{name:<14} {steps:11d} {wall:8.1f} {success:8.0%}")


# --------------------------------------------------------------------------- the suite
def run_suite(checkpoint: str | None, quick: bool, families: list[str] | None,
              save: str | None = None, combine: list[str] | None = None,
              seeds: int = 1) -> int:
    """The learned low level and mpc behind convex on the suite (or, with ``combine``, the saved
    records of earlier runs): tables and targets. ``save`` writes the records as JSON."""
    import json

    from experiments.evaluation import Evaluation, Setup, Target, compare, fmt, report, table
    from maze import suite

    ddpg = Setup(controller="ddpg", planner="convex", label="ddpg + convex",
                 controller_params={"checkpoint": checkpoint} if checkpoint else {})
    mpc = Setup(controller="mpc", planner="convex", label="mpc + convex")
    if combine:
        records = [r for path in combine for r in json.loads(Path(path).read_text())]
        results = {s.name: Evaluation(s.name, [r for r in records if r.get("setup") == s.name])
                   for s in (ddpg, mpc)}
    else:
        results = compare([ddpg, mpc], layouts=families or suite.families(), quick=quick,
                          seeds=range(seeds))
    if save:
        every = [r for res in results.values() for r in res.records]
        Path(save).write_text(json.dumps(every, indent=1, default=str) + "\n")
    source = (f"records saved by {len(combine)} runs" if combine
              else checkpoint or "the default checkpoint")
    print(f"suite benchmark (suite {suite.VERSION}{', quick' if quick else ''}): ddpg "
          f"({source}) and mpc behind convex, from each layout's start to its goal")
    fams = list(dict.fromkeys(r["family"] for res in results.values() for r in res.records))
    for fam in fams:
        print(table({n: r.where(family=fam).summary for n, r in results.items()},
                    title=f"family {fam}"))
    print(table({n: r.summary for n, r in results.items()}, title="all"))
    for name, res in results.items():
        if res.summary["failures"]:
            print(f"{name} failures: " + "; ".join(res.summary["failures"]))
    d, m = results[ddpg.name].summary, results[mpc.name].summary
    print()
    report([
        Target("ddpg + convex: success >= 95 %", d["success_rate"] >= 0.95,
               f"{d['success_rate']:.1%}"),
        Target("ddpg + convex: no falls into holes", d["falls"] == 0, f"{d['falls']} falls"),
        Target("ddpg + convex: median arrival speed <= 2 cm/s",
               d["median_arrival_speed_mps"] is not None
               and d["median_arrival_speed_mps"] <= 0.02,
               fmt(d["median_arrival_speed_mps"], ".3f") + " m/s"),
        Target("ddpg + convex: wall hits per metre <= 2 x mpc's",
               d["hits_per_m"] <= 2 * m["hits_per_m"],
               f"{d['hits_per_m']:.2f} vs {m['hits_per_m']:.2f}"),
        Target("ddpg + convex: median time to goal <= mpc's",
               d["median_time_to_goal_s"] is not None and m["median_time_to_goal_s"] is not None
               and d["median_time_to_goal_s"] <= m["median_time_to_goal_s"],
               f"{fmt(d['median_time_to_goal_s'])} s vs {fmt(m['median_time_to_goal_s'])} s"),
    ])
    return 0


# --------------------------------------------------------------------------- main
ORDER = ("rays 2 x 16", "none", "patch 2 x 9 x 9")  # observations, in the table's order
ABLATIONS_START = "<!-- learned-ablations:start -->"
ABLATIONS_END = "<!-- learned-ablations:end -->"


def _variant(r: dict) -> tuple[str, str, str]:
    """``(observation, demonstrations, policy)`` of a training run's ``result.json``, read
    from what it ran with (not from its variant's name)."""
    cfg = r["config"]
    sensing = (cfg["task"].get("env") or {}).get("sensing") or {}
    rays, patch = int(sensing.get("rays") or 0), int(sensing.get("patch") or 0)
    obs = " + ".join([*([f"rays 2 x {rays}"] if rays else []),
                      *([f"patch 2 x {patch} x {patch}"] if patch else [])]) or "none"
    agent = r.get("agent") or {}
    if not r.get("demos"):
        demos = "none"
    elif float(agent.get("bc_weight") or 0) == 0:
        demos = "in replay only (no BC)"
    else:
        demos = "BC + Q-filter" if agent.get("q_filter", True) else "BC"
    residual = cfg["task"].get("residual") or {}
    policy = f"residual over {residual['base']}" if residual.get("base") else "full"
    return obs, demos, policy


def ablation_rows(sweep_dir: str | Path) -> list[dict]:
    """Per setting of a ``+sweep=learned`` run (observation, demonstrations, policy, as each
    run ran): the last evaluation's success per seed, the teacher's success (of its
    demonstrations), episodes, CPU and wall seconds per run.

    Raises:
        FileNotFoundError: no ``result.json`` under ``sweep_dir``.
    """
    from experiments.results import training_results

    rows: dict[tuple, dict] = {}
    for r in training_results(sweep_dir):
        key = _variant(r)
        row = rows.setdefault(key, {"key": key, "seeds": {}, "cpu": [], "wall": [],
                                    "episodes": r["total_episodes"], "teacher": None})
        row["seeds"][int(r["config"]["seed"])] = float(r["success_per_epoch"][-1]["success_rate"])
        row["cpu"].append(float(r.get("cpu_time_s") or float("nan")))
        row["wall"].append(float(r["wall_time_s"]))
        demos = r.get("demos") or {}
        if demos.get("teacher_success") is not None and key[2] == "full":
            row["teacher"] = float(demos["teacher_success"])  # (not behind a residual wrapper)
    demo_order = ("BC + Q-filter", "BC", "in replay only (no BC)", "none")
    return sorted(rows.values(), key=lambda x: (
        x["key"][2] != "full", ORDER.index(x["key"][0]) if x["key"][0] in ORDER else 9,
        demo_order.index(x["key"][1]) if x["key"][1] in demo_order else 9))


def ablation_table(rows: list[dict]) -> str:
    """The markdown table of :func:`ablation_rows`."""
    from experiments.results import seed_cells

    lines = ["| observation | demonstrations | policy | success (mean ± sd) | per seed | "
             "episodes | CPU s / run | wall s / run |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        obs, demos, policy = r["key"]
        mean, seeds = seed_cells(r["seeds"])
        n = len(r["seeds"])
        lines.append(f"| {obs} | {demos} | {policy} | {mean} | {seeds} "
                     f"({n} seed{'s' if n > 1 else ''}) | {r['episodes']} | "
                     f"{np.nanmean(r['cpu']):.0f} | {np.mean(r['wall']):.0f} |")
    teachers = sorted({r["teacher"] for r in rows if r["teacher"] is not None})
    if teachers:
        lines.append("")
        shown = ", ".join(f"{t:.0%}" for t in teachers)
        lines.append(f"The teacher (cmpc) on the same task: {shown} of its demonstration "
                     f"episodes (3 chained hops each).")
    return "\n".join(lines)


def write_between(path: str | Path, table: str, start: str = ABLATIONS_START,
                  end: str = ABLATIONS_END) -> None:
    """Replaces the text between the markers ``start`` and ``end`` of ``path`` by ``table``.

    Raises:
        ValueError: the markers are missing or out of order (the file named).
    """
    from experiments.results import replace_between

    path = Path(path)
    try:
        path.write_text(replace_between(path.read_text(), table, start, end))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def main(argv: list[str] | None = None) -> int:
    import torch

    parser = argparse.ArgumentParser(prog="python -m experiments.bench rl")
    parser.add_argument("--episodes", type=int, default=80, help="training episodes timed")
    parser.add_argument("--steps", type=int, default=4000, help="random-action steps timed")
    parser.add_argument("--max-episodes", type=int, default=2000,
                        help="episode budget of the time-to-90 %% runs")
    parser.add_argument("--no-target", action="store_true", help="skip the time-to-90 %% runs")
    parser.add_argument("--peer", choices=["sb3"], help="also train SB3 DDPG + HER, TD3 + HER")
    parser.add_argument("--peer-episodes", type=int, default=None,
                        help="our episode budget in the SB3 comparison (default: the task's)")
    parser.add_argument("--peer-budget", choices=["steps", "wall"], default="steps",
                        help="the SB3 comparison's budget: ours' agent steps (default) or ours' "
                             "training wall time (not reproducible across machines)")
    parser.add_argument("--suite", action="store_true",
                        help="the policy behind convex on the generalisation suite, with mpc")
    parser.add_argument("--checkpoint", default=None, help="--suite: the policy (.pt)")
    parser.add_argument("--quick", action="store_true", help="--suite: the quick subset")
    parser.add_argument("--families", default=None, help="--suite: comma-separated families")
    parser.add_argument("--save", default=None, help="--suite: write the episodes to this JSON")
    parser.add_argument("--combine", nargs="+", default=None,
                        help="--suite: print the table of episodes saved by earlier runs")
    parser.add_argument("--seeds", type=int, default=None,
                        help="training seeds of the time-to-90 %% runs (default 5); --suite: "
                             "run seeds (default 1)")
    parser.add_argument("--final-episodes", type=int, default=200,
                        help="episodes of the trained policy's final evaluation, per seed")
    parser.add_argument("--ablations", default=None,
                        help="print the table of a +sweep=learned run directory")
    parser.add_argument("--docs", default=None,
                        help="--ablations: also write the table into this docs page")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides of configs/train.yaml")
    args = parser.parse_args(argv)
    if args.peer_budget == "wall" and args.peer != "sb3":
        parser.error("--peer-budget wall is the budget of the SB3 comparison: it needs "
                     "--peer sb3")
    if args.ablations:
        table = ablation_table(ablation_rows(args.ablations))
        print(table)
        if args.docs:
            write_between(args.docs, table)
        return 0
    if args.suite:
        fams = [x.strip() for x in args.families.split(",")] if args.families else None
        return run_suite(args.checkpoint, args.quick, fams, args.save, args.combine,
                         args.seeds or 1)
    overrides = list(args.overrides)
    if not any(o.startswith("task=") for o in overrides):
        overrides.insert(0, "task=local_vel")
        if not any(o.startswith("rl=") for o in overrides):
            overrides.insert(1, "rl=ddpg_vel")
    if args.peer == "sb3":
        import_sb3()  # fail before anything runs
    cfg = _compose(overrides)
    torch.set_num_threads(int(cfg.num_threads or 1))
    if args.peer == "sb3":
        return _peer(cfg, overrides, args)

    from experiments.evaluation import Target, load, report
    from experiments.training import build_env

    n = int(cfg.task.get("n_envs") or 1)
    repeat = int(cfg.task.get("action_repeat") or 1)
    rng = np.random.default_rng(0)
    single = build_env(_unrepeated(cfg.task))
    c0 = time.process_time()
    base = random_steps(single, args.steps, rng)
    base_cpu = (time.process_time() - c0) / args.steps
    single.close()
    vector, cpus = {}, {}
    for mode in ("sync", "async", "sharded"):
        if n > 1:
            venv = _vector(cfg.task, n, mode)
            try:
                random_vector_steps(venv, 4 * n, rng)  # warm-up: workers started, envs reset
                cpus[mode] = {}
                vector[mode] = random_vector_steps(venv, args.steps, rng, cpus[mode])
            finally:
                venv.close()
    today = _train_throughput(todays_schedule(overrides), args.episodes)
    ours = _train_throughput(copy.deepcopy(cfg), args.episodes)
    b = cfg.task.budget
    print(f"rl benchmark: task {cfg.task.name} ({cfg.task.env_id}, goal size "
          f"{4 if cfg.task.env.get('goal_velocity') else 2}), nets "
          f"{list(cfg.rl.agent.hidden_sizes)}, action repeat {repeat}, torch threads "
          f"{cfg.num_threads}; today: 1 env, 2 episodes + 40 updates of 256 per cycle; ours: "
          f"{n} envs ({cfg.task.get('vector') or 'sync'}), {b.n_episodes_per_cycle} episodes + "
          f"{b.n_batches} updates of {cfg.rl.schedule.batch_size} per cycle")
    head = f"{'what':<44} {'env steps/s':>11} {'ratio':>6}"
    print(head)
    print("-" * len(head))
    print(f"{'1 env, random actions (baseline)':<44} {base:11.0f} {1.0:6.2f}")
    for mode, sps in vector.items():
        label = f"{n} envs, {mode} vector env, random actions"
        print(f"{label:<44} {sps:11.0f} {sps / base:6.2f}")
    for label, r in (("training, today's (1 env)", today), (f"training, ours ({n} envs)", ours)):
        print(f"{label:<44} {r['sps']:11.0f} {r['sps'] / base:6.2f}")
    for label, r in (("today's", today), ("ours", ours)):
        print(f"  {label}: {r['episodes']} episodes, {r['agent_steps']} agent steps, "
              f"{r['n_updates']} updates ({r['updates']:.0f} updates/s) in {r['wall']:.1f} s")
    if vector:
        best = max(vector, key=vector.get)
        print(f"vector env by measurement: {best} ({vector[best] / base:.2f} x one env; "
              f"{load()})")
        cores = os.cpu_count() or 1
        print(f"CPU per env step (this process and the workers): 1 env "
              f"{base_cpu * 1e6:.0f} us; " + ", ".join(
                  f"{m} {c['per_step'] * 1e6:.0f} us" for m, c in cpus.items()))
        print(f"  on {cores} free cores the workers' modes could reach at most "
              + ", ".join(f"{m} {min(cores, 8) * base_cpu / c['per_step']:.2f} x"
                          for m, c in cpus.items() if m != "sync")
              + " (CPU per step against one env's, all cores busy)")
        report([Target(f"a vector env of {n} >= 1.6 x one env's steps/s",
                       vector[best] / base >= 1.6,
                       f"{best} {vector[best] / base:.2f} x at {load()}")])
    if args.no_target:
        return 0
    print()
    seeds = range(args.seeds or 5)
    print(f"time to {TARGET:.0%} on {cfg.task.name} (evaluations excluded; budget "
          f"{args.max_episodes} episodes; {load()}):")
    today = _to_target(todays_schedule(overrides), args.max_episodes, TARGET)
    if today["wall"] is not None:
        print(f"  today's trainer (seed 0) {today['wall']:7.1f} s, {today['episodes']} episodes")
    else:
        print(f"  today's trainer (seed 0) not reached: best {today['best']:.0%} after "
              f"{today['total_episodes']} episodes, {today['total_wall']:.1f} s")
    ours = [_to_target(cfg, args.max_episodes, TARGET, seed=s,
                       final_episodes=args.final_episodes) for s in seeds]
    targets = seeds_table(ours, "ours")
    first = ours[0]
    if first["wall"] is not None and today["wall"] is not None:
        print(f"  speed-up over today's trainer (seed 0): {today['wall'] / first['wall']:.2f} x")
    print()
    report(targets)
    return 0


def _peer(cfg, overrides: list[str], args) -> int:
    """Ours, then SB3 DDPG + HER and TD3 + HER on the same task, with the same budget of agent
    steps (``args.peer_budget == "steps"``) or of training wall time (``"wall"``); curves,
    times and targets."""
    import tempfile

    from experiments.evaluation import load
    from experiments.training import buffer_kwargs, task_demos
    from rl import train
    from rl.demos import read_demos

    env, eval_env, agent, buffer, config, T = _setup(copy.deepcopy(cfg))
    per_epoch = config.n_cycles * config.n_episodes_per_cycle
    if args.peer_episodes is not None:
        config.n_epochs = max(1, -(-args.peer_episodes // per_epoch))
    demos = None
    try:
        with tempfile.TemporaryDirectory() as tmp:
            demo_buffer, info = task_demos(cfg, agent, buffer, buffer_kwargs(cfg.rl)[1], T,
                                           Path(tmp))
            if info is not None:
                demos = read_demos(info["file"])[1]
                print(f"demonstrations: {info['episodes']} episodes, {info['transitions']} "
                      f"transitions ({info['file']}); ours: a demonstration buffer with BC + "
                      f"Q-filter, SB3: the same transitions pre-filled into its replay")
        result = train(env, agent, buffer, config, eval_env=eval_env, demo_buffer=demo_buffer)
    finally:
        env.close()
        eval_env.close()
    total = result.total_env_steps
    every = max(1, total // config.n_epochs)
    wall = args.peer_budget == "wall"
    budget_s = result.wall_history[-1]
    runs = {"ours (DDPG+HER)": PeerRun(
        history=list(zip(result.wall_history, result.steps_history, result.success_history,
                         strict=True)),
        agent_steps=total, wall_s=budget_s, cpu_s=result.cpu_history[-1], stop="steps",
        load=os.getloadavg() if hasattr(os, "getloadavg") else None)}
    for algo in ("DDPG", "TD3"):
        runs[f"SB3 {algo}+HER"] = train_sb3(
            algo, cfg, total, every, config.n_eval_episodes, demos=demos,
            wall_budget=budget_s if wall else None, marks=result.wall_history if wall else ())
    repeat = int(cfg.task.get("action_repeat") or 1)
    task = (f"SB3 side by side: task {cfg.task.name} ({cfg.task.env_id}), action repeat "
            f"{repeat}, chained hops {cfg.task.get('chain_hops') or 1}")
    if wall:
        marks = ", ".join(f"{m:.1f}" for m in result.wall_history)
        print(f"{task}, budget {budget_s:.1f} s of training wall time each (ours' run of "
              f"{result.total_episodes} episodes, {total} agent steps), evaluation "
              f"{config.n_eval_episodes} single hops at ours' marks ({marks} s) and at the "
              f"end (time excluded), torch threads {cfg.num_threads}")
        print(f"a wall-clock budget is not reproducible across machines or loads: the agent "
              f"steps each algorithm reaches within it depend on the machine and on what else "
              f"runs on it ({load()} at the end)")
    else:
        print(f"{task}, budget {total} agent steps each, evaluation {config.n_eval_episodes} "
              f"single hops every {every} agent steps (time excluded), torch threads "
              f"{cfg.num_threads} ({load()} at the end)")
    _print_curves({name: run.history for name, run in runs.items()})
    print()
    print(f"{'algorithm':<18} {'final':>6} {'best':>6} {f'wall s to {TARGET:.0%}':>12} "
          f"{'agent steps to it':>17} {'train wall s':>12} {'train CPU s':>11} "
          f"{'agent steps':>11}")
    firsts = {}
    for name, run in runs.items():
        hist = run.history
        hit = _first(hist, TARGET)
        firsts[name] = hit
        print(f"{name:<18} {hist[-1][2]:6.0%} {max(h[2] for h in hist):6.0%} "
              f"{(f'{hit[0]:.1f}' if hit else 'not reached'):>12} "
              f"{(str(hit[1]) if hit else '-'):>17} {run.wall_s:12.1f} {run.cpu_s:11.1f} "
              f"{run.agent_steps:11d}")
    print("load (1 / 5 / 15 min) at the end of each: " + "; ".join(
        f"{name} " + (" / ".join(f"{x:.1f}" for x in run.load) if run.load else "unknown")
        for name, run in runs.items()))
    if wall:
        for name, run in runs.items():
            if name.startswith("SB3"):
                why = {"wall budget": "stopped by the wall budget",
                       "step cap": f"stopped by the bound of {WALL_STEP_CAP} x ours' agent "
                                   f"steps before the wall budget"}[run.stop]
                print(f"  {name}: {why} after {run.agent_steps} agent steps "
                      f"({run.agent_steps / max(total, 1):.2f} x ours')")
    ours = firsts["ours (DDPG+HER)"]
    peers = [h for k, h in firsts.items() if k.startswith("SB3") and h is not None]
    if ours is not None:
        verdict = "PASS" if not peers or ours[0] < min(p[0] for p in peers) else "MISS"
        print(f"{verdict}  ours reaches {TARGET:.0%} in less wall time than SB3's better "
              f"algorithm")
    else:
        print(f"MISS  ours did not reach {TARGET:.0%} within the budget")
    if wall:
        finals = {name: run.history[-1][2] for name, run in runs.items()}
        top = max(finals.values())
        best = [name for name, s in finals.items() if s == top]
        others = ", ".join(f"{name} {s:.0%}" for name, s in finals.items() if s != top)
        who = best[0] if len(best) == 1 else " and ".join(best) + " (tied)"
        print(f"best final success within the same {budget_s:.1f} s of training wall time: "
              f"{who}, {top:.0%}" + (f" (the others: {others})" if others else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
