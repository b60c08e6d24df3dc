"""Training loop of goal-conditioned DDPG + HER on a gymnasium goal env.

The schedule follows the reference (section 4.2.4) and the usual DDPG + HER practice: ``epochs``
of ``cycles``; each cycle collects ``n_episodes_per_cycle`` exploratory episodes into the replay
buffer, then takes ``n_batches`` gradient steps and moves the target networks (once per cycle by
default, or after every batch). Each epoch ends with an evaluation of the deterministic policy,
TensorBoard scalars and checkpoints (``last.pt`` with the replay buffer beside it, and
``best.pt`` by evaluation success).

Checkpoints survive a kill at any moment. Each epoch's set is one *generation* (the epochs done):
the replay buffer goes to a new file of its own (``replay-<generation>.npz``) beside the
previous generation's, then ``last.pt`` (which names that file, its checksum and generation) is
moved into place, and only then is ``best.pt`` written and the previous replay file removed. A
kill before ``last.pt`` is in place leaves the previous generation whole; a kill after it, the
new one; a ``best.pt`` one generation behind (a kill just before it) is rewritten on resume from
the resumed agent, which ``last.pt`` records as the best. Every file is written atomically
(:mod:`maze.files`).

Scalars are logged against the total number of training env steps: ``eval/success_rate``,
``eval/episode_length``, ``charts/episode_length`` (mean training episode length of the epoch),
``charts/episodes_per_epoch``, ``charts/SPS`` (training env steps per wall-clock second,
updates included), ``losses/actor`` and ``losses/critic`` (epoch means), and with a curriculum
(:mod:`rl.curriculum`) ``curriculum/stage`` (the stage the epoch trained in).

The training env may be one env or a ``gymnasium.vector.VectorEnv`` of several
(:mod:`rl.collect`): then each cycle collects its episodes from all envs at once, one batched
actor call per step, and the cycle's gradient steps follow in one block.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter
from tqdm.auto import tqdm

from maze.files import atomic_write, remove_stale_temps
from rl.checkpoint import file_digest
from rl.collect import VectorCollector, env_rng_states, set_env_rng_states
from rl.curriculum import Curriculum
from rl.ddpg import DDPG
from rl.replay import CheckpointError, HerReplayBuffer

log = logging.getLogger(__name__)

LAST, BEST = "last.pt", "best.pt"
REPLAY = "replay-{generation:06d}.npz"  # the replay buffer of one checkpoint generation
LAST_REPLAY = "last.replay.npz"  # the replay file of runs written before generations
# Fields that may differ between a run and its resumption without changing what is learnt.
_RESUME_FREE = {"n_epochs", "progress", "num_threads"}


@dataclass
class TrainConfig:
    """Schedule of a training run (plain fields).

    Attributes:
        n_epochs: epochs; each ends with an evaluation and checkpoints.
        n_cycles: cycles per epoch.
        n_episodes_per_cycle: exploratory episodes collected per cycle.
        n_batches: gradient steps per cycle.
        batch_size: transitions per gradient step.
        n_eval_episodes: deterministic episodes per evaluation.
        target_update: ``"cycle"`` (targets move once after the cycle's batches) or ``"batch"``
            (after every gradient step).
        seed: seed of the env's first reset (the eval env gets ``seed + 1``); None for entropy.
        num_threads: torch CPU threads during training (restored afterwards); None keeps the
            current setting.
        progress: show a tqdm progress bar.
        target_success: stop after the first evaluation that reaches this success rate (the
            time-to-target measurements of ``experiments.bench rl``); None trains the whole
            budget.
        demo_batch_size: transitions drawn from the demonstration buffer per gradient step
            (with ``train(demo_buffer=...)``; Nair et al. 2018 draw 128 beside 1024).
    """

    n_epochs: int = 20
    n_cycles: int = 10
    n_episodes_per_cycle: int = 2
    n_batches: int = 40
    batch_size: int = 256
    n_eval_episodes: int = 10
    target_update: str = "cycle"
    seed: int | None = 0
    num_threads: int | None = 1
    progress: bool = True
    target_success: float | None = None
    demo_batch_size: int = 64

    def __post_init__(self) -> None:
        if self.target_update not in ("cycle", "batch"):
            raise ValueError(f"target_update must be cycle or batch, got {self.target_update!r}")
        for name in ("n_epochs", "n_cycles", "n_episodes_per_cycle", "batch_size"):
            if getattr(self, name) <= 0:
                raise ValueError(f"TrainConfig.{name} must be positive, got {getattr(self, name)}")
        if self.n_batches < 0 or self.n_eval_episodes < 0:
            raise ValueError("TrainConfig.n_batches and n_eval_episodes must be >= 0")


@dataclass
class TrainResult:
    """Outcome of :func:`train`.

    Attributes:
        success_history: evaluation success rate in ``[0, 1]`` after each epoch (all epochs of
            the run, including those before a resume).
        best_success: highest value of ``success_history`` (-1 when there was no epoch).
        total_env_steps: training env steps taken.
        total_episodes: training episodes collected.
        last_checkpoint: path of ``last.pt`` (None without a checkpoint_dir).
        best_checkpoint: path of ``best.pt`` (None without a checkpoint_dir).
        epochs_trained: epochs run by this call (a resumed run's earlier epochs not counted).
        budget_spent: set when a resumed run had no epoch left to train: why nothing was
            trained (the resumed epochs already reach ``n_epochs``).
        wall_history: training wall time (s, evaluations excluded) at each epoch's end, since
            the start of this call.
        cpu_history: training CPU time (s, this process's ``time.process_time``: the workers of
            an async vector env not counted; evaluations excluded) at each epoch's end, since
            the start of this call.
        episodes_history: training episodes collected at each epoch's end.
        steps_history: training agent steps at each epoch's end.
        stage_began: with a curriculum, the epoch (from 1) each stage reached began with (all
            epochs of the run; a stage reached after the last epoch is listed too).
    """

    success_history: list[float] = field(default_factory=list)
    best_success: float = -1.0
    total_env_steps: int = 0
    total_episodes: int = 0
    last_checkpoint: Path | None = None
    best_checkpoint: Path | None = None
    epochs_trained: int = 0
    budget_spent: str | None = None
    wall_history: list[float] = field(default_factory=list)
    cpu_history: list[float] = field(default_factory=list)
    episodes_history: list[int] = field(default_factory=list)
    steps_history: list[int] = field(default_factory=list)
    stage_began: list[int] = field(default_factory=list)


def env_dims(env: gym.Env) -> tuple[int, int, int]:
    """``(obs_dim, goal_dim, action_dim)`` of a goal env (or vector env) with dict
    observations."""
    space = getattr(env, "single_observation_space", env.observation_space)
    action_space = getattr(env, "single_action_space", env.action_space)
    return (
        int(space["observation"].shape[0]),
        int(space["desired_goal"].shape[0]),
        int(action_space.shape[0]),
    )


def obs_layout_of(env: gym.Env | gym.vector.VectorEnv):
    """The observation layout (:class:`maze.observation.ObsLayout`) of a goal env, a wrapped one
    or a vector env of them, or None for an env that does not declare one."""
    if isinstance(env, gym.vector.VectorEnv):
        try:
            return env.get_attr("obs_layout")[0]
        except AttributeError:
            return None
    return getattr(env.unwrapped, "obs_layout", None)


def make_agent_and_buffer(
    env: gym.Env,
    seed: int | None,
    *,
    capacity: int,
    max_episode_steps: int | None = None,
    agent_kwargs: dict[str, Any] | None = None,
    buffer_kwargs: dict[str, Any] | None = None,
) -> tuple[DDPG, HerReplayBuffer]:
    """An agent and a replay buffer sized for ``env``, with generators derived from ``seed``.

    Args:
        env: the goal env (dims and ``compute_reward`` are read from it).
        seed: root seed; the agent and the buffer get independent child generators.
        capacity: buffer capacity in episodes (transitions / max_episode_steps).
        max_episode_steps: episode limit; defaults to the env's time limit
            (``env.spec.max_episode_steps``, else ``env.unwrapped.max_episode_steps`` or
            ``env.unwrapped.max_steps``).
        agent_kwargs: keyword arguments of :class:`rl.ddpg.DDPG`.
        buffer_kwargs: keyword arguments of :class:`rl.replay.HerReplayBuffer` (strategy, k, ...).
    """
    vector = isinstance(env, gym.vector.VectorEnv)
    if max_episode_steps is None and not vector:
        max_episode_steps = getattr(env.spec, "max_episode_steps", None) if env.spec else None
    for name in ("max_episode_steps", "max_steps"):
        if max_episode_steps is None and not vector:
            max_episode_steps = getattr(env.unwrapped, name, None)
    if max_episode_steps is None:
        raise ValueError("the env has no time limit; pass max_episode_steps")
    obs_dim, goal_dim, action_dim = env_dims(env)
    reward_fn = reward_function(env)
    base = getattr(reward_fn, "__self__", None)
    if getattr(base, "arrival_ends", False) and "compute_done" not in (buffer_kwargs or {}):
        buffer_kwargs = {**(buffer_kwargs or {}), "compute_done": base.goal_arrived}
    agent_seq, buffer_seq = np.random.SeedSequence(seed).spawn(2)
    agent_kwargs = dict(agent_kwargs or {})
    if "obs_layout" not in agent_kwargs:  # the policy records what it was trained on
        agent_kwargs["obs_layout"] = obs_layout_of(env)
    agent = DDPG(obs_dim, goal_dim, action_dim, rng=np.random.default_rng(agent_seq),
                 **agent_kwargs)
    buffer = HerReplayBuffer(capacity, int(max_episode_steps), obs_dim, goal_dim, action_dim,
                             reward_fn, rng=np.random.default_rng(buffer_seq),
                             **(buffer_kwargs or {}))
    return agent, buffer


def reward_function(env: gym.Env | gym.vector.VectorEnv):
    """The vectorised ``compute_reward`` of a goal env; of a vector env, that of a copy of its
    env built in this process (``env_fns[0]``) for an asynchronous one."""
    if isinstance(env, gym.vector.SyncVectorEnv):
        return env.envs[0].unwrapped.compute_reward
    if isinstance(env, gym.vector.VectorEnv):
        local = env.env_fns[0]()
        return local.unwrapped.compute_reward
    return env.unwrapped.compute_reward


def rollout(
    env: gym.Env, agent: DDPG, deterministic: bool, max_steps: int
) -> dict[str, np.ndarray]:
    """Runs one episode (reset without a seed) until it terminates or is truncated.

    Returns:
        ``obs (L+1, obs_dim)``, ``achieved_goal (L+1, goal_dim)``, ``desired_goal (L, goal_dim)``,
        ``action (L, action_dim)``, ``reward (L,)``, ``terminated (L,)`` and ``success`` (the
        last step's ``info["is_success"]``, a 0-d bool array).

    Raises:
        ValueError: the episode runs longer than ``max_steps``.
    """
    obs, _ = env.reset()
    o, ag, g, a, r, term = [obs["observation"]], [obs["achieved_goal"]], [], [], [], []
    info: dict = {}
    while True:
        action = agent.act(obs["observation"], obs["desired_goal"], deterministic=deterministic)
        g.append(obs["desired_goal"])
        obs, reward, terminated, truncated, info = env.step(action)
        o.append(obs["observation"])
        ag.append(obs["achieved_goal"])
        a.append(action)
        r.append(reward)
        term.append(terminated)
        if terminated or truncated:
            break
        if len(a) >= max_steps:
            raise ValueError(
                f"episode exceeded max_episode_steps={max_steps} without ending; give the env a "
                f"time limit of at most that many steps"
            )
    return {
        "obs": np.asarray(o, dtype=np.float32),
        "achieved_goal": np.asarray(ag, dtype=np.float32),
        "desired_goal": np.asarray(g, dtype=np.float32),
        "action": np.asarray(a, dtype=np.float32),
        "reward": np.asarray(r, dtype=np.float32),
        "terminated": np.asarray(term, dtype=bool),
        "success": np.asarray(bool(info.get("is_success", False))),
    }


def evaluate(env: gym.Env, agent: DDPG, n_episodes: int, max_steps: int) -> tuple[float, float]:
    """Success rate (last step's ``is_success``) and mean length of deterministic episodes
    (of one env, or of a vector env's envs together)."""
    if n_episodes == 0:
        return float("nan"), float("nan")
    if isinstance(env, gym.vector.VectorEnv):
        collector = VectorCollector(env, max_steps)
        collector.restart()
        episodes = collector.collect(agent, n_episodes, deterministic=True)
    else:
        episodes = [rollout(env, agent, True, max_steps) for _ in range(n_episodes)]
    success = float(np.mean([bool(ep["success"]) for ep in episodes]))
    return success, float(np.mean([len(ep["action"]) for ep in episodes]))


def _hyperparameter_text(config: TrainConfig, agent: DDPG, buffer: HerReplayBuffer) -> str:
    rows = [f"|train.{k}|{v}|" for k, v in dataclasses.asdict(config).items()]
    rows += [f"|agent.{k}|{v}|" for k, v in agent.config().items()]
    rows += [f"|buffer.{k}|{v}|" for k, v in buffer.config().items()]
    return "|param|value|\n|-|-|\n" + "\n".join(rows)


def train(
    env: gym.Env | Callable[[], gym.Env],
    agent: DDPG,
    buffer: HerReplayBuffer,
    config: TrainConfig,
    *,
    eval_env: gym.Env | None = None,
    log_dir: str | Path | None = None,
    checkpoint_dir: str | Path | None = None,
    resume: str | Path | None = None,
    demo_buffer: HerReplayBuffer | None = None,
    curriculum: Curriculum | None = None,
) -> TrainResult:
    """Trains ``agent`` on ``env`` with hindsight replay from ``buffer``.

    Args:
        env: the goal env, or a function that makes it.
        agent: the DDPG agent (its dims must match the env).
        buffer: the replay buffer; its ``max_episode_steps`` bounds episode length.
        config: the schedule.
        eval_env: env for evaluation; the training env when None.
        log_dir: TensorBoard directory; no logging when None.
        checkpoint_dir: where ``last.pt``, the replay file it names and ``best.pt`` go; none
            when None.
        resume: a ``last.pt`` to continue from. Agent, buffer, env random streams and progress
            are restored, so the run continues as if it had not stopped (same seed, same config).
            The earlier run's ``best.pt`` is carried into ``checkpoint_dir``, so the best policy
            is kept even when no later epoch beats it. When the resumed epochs already reach
            ``config.n_epochs``, nothing is trained and :attr:`TrainResult.budget_spent` says so.

        demo_buffer: demonstrations (:mod:`rl.demos`), sampled ``config.demo_batch_size``
            transitions per gradient step beside the replay minibatch (the agent's
            ``bc_weight`` sets their behaviour-cloning loss). Not saved with ``last.pt``: a
            resumed run is given the same file again.
        curriculum: stages of the training envs' mix (:mod:`rl.curriculum`), advanced after
            each epoch's evaluation; the evaluation env keeps its own. Its stage is saved in
            ``last.pt`` and restored on resume (a checkpoint without one resumes in stage 0).

    Returns:
        The per-epoch evaluation history and counters.
    """
    if not isinstance(env, gym.Env | gym.vector.VectorEnv):
        env = env()
    if env_dims(env) != (agent.obs_dim, agent.goal_dim, agent.action_dim):
        raise ValueError(f"env dims {env_dims(env)} do not match the agent's "
                         f"{(agent.obs_dim, agent.goal_dim, agent.action_dim)}")
    eval_env = eval_env if eval_env is not None else env
    T = buffer.max_episode_steps
    seed = config.seed
    if curriculum is not None:
        curriculum.apply(env)
    env.reset(seed=seed)
    if eval_env is not env:
        eval_env.reset(seed=seed + 1 if seed is not None else None)
    collector = VectorCollector(env, T) if isinstance(env, gym.vector.VectorEnv) else None

    result = TrainResult()
    start_epoch = 0
    ckpt_dir = Path(checkpoint_dir) if checkpoint_dir is not None else None
    if ckpt_dir is not None:
        ckpt_dir.mkdir(parents=True, exist_ok=True)
        result.last_checkpoint, result.best_checkpoint = ckpt_dir / LAST, ckpt_dir / BEST
    if resume is not None:
        last_extra = _resume(Path(resume), agent, buffer, env, eval_env, config, result)
        start_epoch = int(last_extra["epochs_done"])
        _resume_stage(Path(resume), last_extra, curriculum, env)
        if ckpt_dir is not None:
            _carry_best(Path(resume), last_extra, ckpt_dir / BEST, agent, result)
        if start_epoch >= config.n_epochs:
            result.budget_spent = (
                f"resume {resume}: its {start_epoch} epochs already reach the budget of "
                f"{config.n_epochs} epochs; nothing left to train (raise n_epochs to train more)")
            log.warning("%s", result.budget_spent)

    writer = None
    if log_dir is not None:
        # On resume, drop scalars a killed run logged after its checkpoint (later steps).
        purge = result.total_env_steps + 1 if resume is not None else None
        writer = SummaryWriter(str(log_dir), purge_step=purge)
        if resume is None:
            writer.add_text("hyperparameters", _hyperparameter_text(config, agent, buffer))
    previous_threads = torch.get_num_threads()
    if config.num_threads is not None:
        torch.set_num_threads(config.num_threads)
    bar = tqdm(total=config.n_epochs * config.n_cycles, initial=start_epoch * config.n_cycles,
               disable=not config.progress, desc="train", unit="cycle")
    train_wall = train_cpu = 0.0
    try:
        for epoch in range(start_epoch, config.n_epochs):
            start, steps_before = time.perf_counter(), result.total_env_steps
            start_cpu = time.process_time()
            stage = curriculum.stage if curriculum is not None else None
            if collector is not None:
                collector.restart()  # every epoch from fresh resets: a resume goes on exactly
            losses: list[dict[str, float]] = []
            lengths: list[int] = []
            for _ in range(config.n_cycles):
                if collector is not None:
                    episodes = collector.collect(agent, config.n_episodes_per_cycle)
                else:
                    episodes = [rollout(env, agent, False, T)
                                for _ in range(config.n_episodes_per_cycle)]
                for ep in episodes:
                    buffer.store_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"],
                                         ep["action"], ep["reward"], ep["terminated"])
                    agent.observe_episode(ep["obs"], ep["achieved_goal"], ep["desired_goal"])
                    lengths.append(len(ep["action"]))
                    result.total_env_steps += len(ep["action"])
                    result.total_episodes += 1
                for _ in range(config.n_batches):
                    demo = (demo_buffer.sample(config.demo_batch_size)
                            if demo_buffer is not None and config.demo_batch_size > 0 else None)
                    losses.append(agent.update(buffer.sample(config.batch_size), demo))
                    if config.target_update == "batch":
                        agent.update_targets()
                if config.target_update == "cycle":
                    agent.update_targets()
                bar.update(1)
            epoch_wall = time.perf_counter() - start
            train_wall += epoch_wall
            train_cpu += time.process_time() - start_cpu
            sps = (result.total_env_steps - steps_before) / max(epoch_wall, 1e-9)
            success, eval_length = evaluate(eval_env, agent, config.n_eval_episodes, T)
            result.success_history.append(success)
            result.wall_history.append(train_wall)
            result.cpu_history.append(train_cpu)
            result.episodes_history.append(result.total_episodes)
            result.steps_history.append(result.total_env_steps)
            bar.set_postfix(success=f"{success:.2f}")
            log.info("epoch %d: eval success %.3f, episode length %.1f", epoch, success,
                     np.mean(lengths))
            if writer is not None:
                step = result.total_env_steps
                scalars = {
                    "eval/success_rate": success,
                    "eval/episode_length": eval_length,
                    "charts/episode_length": float(np.mean(lengths)),
                    "charts/episodes_per_epoch": len(lengths),
                    "charts/SPS": sps,
                    "charts/train_wall_s": train_wall,
                }
                if stage is not None:
                    scalars["curriculum/stage"] = stage
                if losses:
                    scalars["losses/actor"] = float(np.mean([x["actor"] for x in losses]))
                    scalars["losses/critic"] = float(np.mean([x["critic"] for x in losses]))
                    if "bc" in losses[0]:
                        scalars["losses/bc"] = float(np.mean([x["bc"] for x in losses]))
                        scalars["losses/q_filter_kept"] = float(np.mean([x["q_filter"]
                                                                         for x in losses]))
                for key, value in scalars.items():
                    writer.add_scalar(key, value, step)
                writer.flush()
            is_best = success > result.best_success
            result.best_success = max(result.best_success, success)
            result.epochs_trained += 1
            if curriculum is not None and curriculum.after_epoch(epoch + 1, success):
                curriculum.apply(env)  # the next epoch's episodes are of the next stage
            if ckpt_dir is not None:
                _checkpoint(ckpt_dir, agent, buffer, env, eval_env, config, result, epoch + 1,
                            is_best, curriculum)
            if config.target_success is not None and success >= config.target_success:
                log.info("epoch %d: success %.3f reached the target %.3f; stopping", epoch,
                         success, config.target_success)
                break
    finally:
        bar.close()
        if writer is not None:
            writer.close()
        torch.set_num_threads(previous_threads)
    if curriculum is not None:
        result.stage_began = list(curriculum.began)
    return result


def _resume_stage(path: Path, extra: dict, curriculum: Curriculum | None, env) -> None:
    """Puts ``curriculum`` (and the training env's mix) at the stage checkpoint ``path``
    recorded; a checkpoint written without a curriculum resumes in stage 0."""
    state = extra.get("curriculum")
    if curriculum is None:
        if state is not None:
            log.warning("resume %s: the checkpoint was in curriculum stage %d, but this run has "
                        "no curriculum", path, state["stage"])
        return
    if state is None:
        log.warning("resume %s: the checkpoint has no curriculum stage; starting at stage 0",
                    path)
        return
    try:
        curriculum.load_state(state)
    except ValueError as err:
        raise CheckpointError(f"checkpoint {path}: {err} (resume with the run's "
                              f"task.curriculum)") from err
    curriculum.apply(env)
    log.info("resumed in curriculum stage %d", curriculum.stage)


def _checkpoint(ckpt_dir: Path, agent: DDPG, buffer: HerReplayBuffer, env: gym.Env,
                eval_env: gym.Env, config: TrainConfig, result: TrainResult, epochs_done: int,
                is_best: bool, curriculum: Curriculum | None = None) -> None:
    """Writes generation ``epochs_done``: its replay buffer (a new file), then ``last.pt`` (the
    commit: it names the replay file), then ``best.pt`` when the epoch is the best, then removes
    the older replay files. A kill at any point leaves one complete generation."""
    generation = epochs_done
    replay = REPLAY.format(generation=generation)
    extra = {
        "generation": generation,
        "epochs_done": epochs_done,
        "total_env_steps": result.total_env_steps,
        "total_episodes": result.total_episodes,
        "success_history": list(result.success_history),
        "best_success": result.best_success,
        "best_generation": _best_generation(result.success_history),
        "env_rng_states": env_rng_states(env),
        "eval_env_rng_states": env_rng_states(eval_env),
        "train_config": dataclasses.asdict(config),
        "replay_file": replay,
        "replay_n_stored_total": buffer.n_stored_total,
    }
    if curriculum is not None:  # (absent without one: such checkpoints stay as they were)
        extra["curriculum"] = curriculum.state()
    buffer.save(ckpt_dir / replay, generation=generation)
    extra["replay_sha256"] = file_digest(ckpt_dir / replay)
    agent.save(ckpt_dir / LAST, extra=extra)
    if is_best:
        agent.save(ckpt_dir / BEST, extra={**extra, "replay_file": None})
    _remove_older_replays(ckpt_dir, keep=replay)


def _best_generation(history: list[float]) -> int | None:
    """The generation (epochs done) of the first epoch with the best success, as ``best.pt``
    records it (a later epoch replaces it only when strictly better)."""
    return int(np.argmax(history)) + 1 if history else None


def _remove_older_replays(ckpt_dir: Path, keep: str) -> None:
    """Removes the replay files of earlier generations (and temporary files of killed
    writers); the generation ``last.pt`` names is kept."""
    for p in [*ckpt_dir.glob("replay-*.npz"), ckpt_dir / LAST_REPLAY]:
        if p.name != keep and p.is_file():
            p.unlink()
    remove_stale_temps(ckpt_dir)


def _resume(path: Path, agent: DDPG, buffer: HerReplayBuffer, env: gym.Env, eval_env: gym.Env,
            config: TrainConfig, result: TrainResult) -> dict:
    """Restores a run from ``path``; returns its ``extra`` (``epochs_done``: epochs done)."""
    extra = agent.load(path)
    if not extra.get("replay_file"):
        raise CheckpointError(f"checkpoint {path}: has no replay buffer to resume from "
                              f"(resume from a {LAST}, not a {BEST})")
    replay = path.parent / extra["replay_file"]
    generation = extra.get("generation")
    if not replay.is_file():
        newer = sorted(p.name for p in path.parent.glob("replay-*.npz"))
        raise CheckpointError(
            f"checkpoint {path}: its replay buffer {replay.name} (generation {generation}) is "
            f"gone" + (f"; the folder holds {', '.join(newer)} of a later generation: resume "
                       f"from the {LAST} beside them" if newer else ""))
    if extra.get("replay_sha256") and file_digest(replay) != extra["replay_sha256"]:
        raise CheckpointError(
            f"replay buffer {replay}: its checksum differs from the one checkpoint {path} "
            f"recorded (damaged, or written by another epoch)")
    meta = buffer.load(replay)
    if generation is not None and meta.get("generation") != generation:
        raise CheckpointError(
            f"replay buffer {replay}: generation {meta.get('generation')} but checkpoint {path} "
            f"is generation {generation} (written by another epoch)")
    if buffer.n_stored_total != extra["replay_n_stored_total"]:
        raise CheckpointError(
            f"replay buffer {replay}: holds {buffer.n_stored_total} stored episodes but checkpoint "
            f"{path} expects {extra['replay_n_stored_total']} (written by another epoch)"
        )
    for key, value in extra["train_config"].items():
        if key not in _RESUME_FREE and getattr(config, key) != value:
            log.warning("resume %s: %s=%r differs from the checkpoint's %r", path, key,
                        getattr(config, key), value)
    # Format 2 files of a single env hold one state under the older key.
    states = extra.get("env_rng_states") or [extra["env_rng_state"]]
    try:
        set_env_rng_states(env, states)
        if eval_env is not env:
            set_env_rng_states(eval_env, extra.get("eval_env_rng_states")
                               or [extra["eval_env_rng_state"]])
    except ValueError as err:
        raise CheckpointError(f"checkpoint {path}: {err} (resume with the run's n_envs)"
                              ) from err
    result.success_history = list(extra["success_history"])
    result.best_success = float(extra["best_success"])
    result.total_env_steps = int(extra["total_env_steps"])
    result.total_episodes = int(extra["total_episodes"])
    log.info("resumed %s after %d epochs", path, extra["epochs_done"])
    return extra


def _carry_best(resumed: Path, last_extra: dict, best: Path, agent: DDPG,
                result: TrainResult) -> None:
    """Puts the resumed run's best policy at ``best`` (the new run's ``best.pt``).

    The earlier run's ``best.pt`` sits beside its ``last.pt``, which records the generation of
    the best epoch. A run killed between writing ``last.pt`` and ``best.pt`` of a best epoch
    left a ``best.pt`` one generation behind; then the resumed agent itself is the best one and
    is written, exactly as that epoch would have written it.

    Raises:
        CheckpointError: the earlier ``best.pt`` is missing, damaged, or not of that run.
    """
    source = resumed.parent / BEST
    generation = last_extra.get("generation")
    want = last_extra.get("best_generation")
    last_is_best = bool(result.success_history) and (
        want == generation if want is not None and generation is not None
        else result.success_history[-1] == result.best_success)
    if source.is_file():
        extra = DDPG.read_checkpoint(source)["extra"]  # checksum verified
        same = (extra.get("generation") == want if want is not None
                else extra.get("best_success") == result.best_success)
        if same:
            if source.resolve() != best.resolve():
                atomic_write(best, source.read_bytes())
            return
        if not last_is_best:
            raise CheckpointError(
                f"checkpoint {source}: generation {extra.get('generation')} (best success "
                f"{extra.get('best_success')}) is not the best generation {want} (success "
                f"{result.best_success}) that {resumed} records (another run's best.pt?)")
    elif not last_is_best:
        raise CheckpointError(
            f"checkpoint {resumed}: its run's {BEST} ({source}) is missing; a resumed run "
            f"carries the best policy over from it")
    agent.save(best, extra={**last_extra, "replay_file": None})


def final_evaluation(agent, env: gym.Env, n_episodes: int, max_steps: int, seed: int,
                     progress: bool = False) -> dict[str, Any]:
    """Deterministic episodes of ``agent`` on ``env`` (at most ``max_steps`` agent steps each):
    success rate, lengths in agent steps, success per layout.

    Args:
        agent: the policy.
        env: the evaluation env; an env over several layouts (``maze.wrappers.MultiLayoutEnv``)
            reports success per layout (its ``index`` and ``layout_names``).
        n_episodes: episodes.
        max_steps: agent steps per episode at most.
        seed: seed of the first reset.
        progress: show a tqdm progress bar over the episodes.
    """
    env.reset(seed=seed)
    base = env.unwrapped
    success, lengths, layouts = [], [], []
    for _ in tqdm(range(n_episodes), desc="final evaluation", unit="episode",
                  disable=not progress, leave=False):
        ep = rollout(env, agent, True, max_steps)
        success.append(bool(ep["success"]))
        lengths.append(len(ep["action"]))
        layouts.append(getattr(base, "index", 0))
    success_a, lengths_a = np.asarray(success, dtype=bool), np.asarray(lengths)
    names = getattr(base, "layout_names", None) or [base.maze.name]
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
