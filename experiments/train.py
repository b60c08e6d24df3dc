"""Training entry: ``python -m experiments.train task=<local|flat> [rl=<ddpg|ddpg_reference>]``.

Trains our goal-conditioned DDPG with hindsight replay (:mod:`rl`; reference, section 4.2.4) on a
task of ``configs/task/``:

- ``local``: the low-level skill, short hops in line of sight on ``LabyrinthLocal-v0``, over the
  kinds of layout a plan follower meets (several layouts per run: each episode picks one).
  Training episodes chain a few hops (``chain_hops``) so that later hops start from a moving
  ball; evaluation is the task itself, one hop from rest;
- ``flat``: one policy for a whole maze, start to goal on ``Labyrinth-v0`` (the reference's flat
  baseline, which made no progress; section 5.1);
- ``track``: the learned low level on real boards: velocity-goal hops on boards with holes
  beside the turns and narrow lattice mazes, the board's local geometry in the observation
  (``task.env.sensing``), demonstrations of the ``cmpc`` low level (``task.demos``, collected
  into a file once and read afterwards; :func:`task_demos`) and, as an ablation, a residual over
  ``cmpc`` (``task.residual``).
- ``track_curriculum``: ``track`` with a curriculum (``task.curriculum``, :mod:`rl.curriculum`):
  from open hops to the hard boards, the next stage when the evaluation success reaches the
  stage's ``advance_at``.

Writes into the Hydra run directory (``outputs/train/<task>-<rl>-s<seed>/<time>-<pid>/``, a
folder of its own per process): TensorBoard events (``tb/<task>-<rl>-s<seed>/``, the config and
the final figures in the HParams plugin), checkpoints each epoch (``checkpoints/last.pt`` with
the replay buffer it names, and ``checkpoints/best.pt``; a kill at any moment leaves a resumable
generation, :mod:`rl.train`) and ``result.json`` (config, per-epoch success, a final evaluation
of the best policy, wall time). Actions are held for ``task.action_repeat`` env steps (the
agent's step; TensorBoard's x axis counts these agent steps). ``export=<file.pt>`` also writes a
small, shippable copy of the best policy (networks and normalisers, no optimiser or replay
state) with a ``.json`` beside it; ``resume=<run_dir>/checkpoints/last.pt`` continues a killed
run. Curves: ``python -m experiments.report_training <run_dir>``.

The library behind this command (layouts, envs, config checks, demonstrations, the training
itself: :func:`run_training`) is :mod:`experiments.training`; this module is the command line.

Before the training envs are built, their memory is estimated from the evaluation env's (built
first) and a ``task.n_envs`` that does not fit the memory limits (``ulimit -v``, the memory cgroup,
the machine's available memory) is refused with the estimate. ``export=`` is checked to be
writable before training, and is written with ``final_eval_episodes=0`` too (its ``.json`` then
has no final evaluation); ``result.json`` is written last, the mark of a finished run.

A resumed run writes into its own folder and carries the earlier run's ``best.pt`` over, so its
folder has ``best.pt``, the final evaluation and the export even when no later epoch beats the
earlier best. A resume whose budget is already spent (its epochs reach ``task.budget.n_epochs``)
trains nothing, says so (a warning, ``budget_spent`` in ``result.json`` and the printed summary)
and still writes the final evaluation and the export of the best policy.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from experiments.config import ConfigError, one_line_errors
from experiments.training import (
    BALL_DIAMETER,
    DEMO_KEYS,
    MIN_WALL,
    ActionRepeat,
    ChainedHops,
    MultiLayoutEnv,
    agent_kwargs,
    agent_steps,
    buffer_kwargs,
    build_env,
    build_layouts,
    build_vector_env,
    check_config,
    check_memory,
    export_policy,
    final_evaluation,
    memory_available,
    replay_bytes,
    residual_spec,
    run_training,
    task_demos,
    teacher_of,
    train_config,
)

# The library of this command is experiments.training (the gym wrappers live in maze.wrappers,
# evaluation and export in rl); its names are re-exported here for code that imported them from
# this entry point.
__all__ = ["BALL_DIAMETER", "DEMO_KEYS", "MIN_WALL", "ActionRepeat", "ChainedHops", "ConfigError",
           "MultiLayoutEnv", "agent_kwargs", "agent_steps", "buffer_kwargs", "build_env",
           "build_layouts", "build_vector_env", "check_config", "check_memory", "export_policy",
           "final_evaluation", "main", "memory_available", "replay_bytes", "residual_spec",
           "run_training", "task_demos", "teacher_of", "train_config"]


@hydra.main(version_base="1.3", config_path="../configs", config_name="train")
def main(cfg: DictConfig) -> float:
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    command = " ".join(["python -m experiments.train", *hc.overrides.task])
    with one_line_errors():
        info = run_training(cfg, hc.runtime.output_dir, command=command)
    final = info["final_evaluation"]
    print(f"{info['task']}: {info['total_episodes']} episodes, {info['total_agent_steps']} agent "
          f"steps of {info['action_repeat']} env steps "
          f"in {info['wall_time_s']:.0f} s; best epoch success {info['best_success']:.2f}"
          + (f"; final success {final['success_rate']:.3f} over {final['episodes']} episodes"
             if final else ""))
    if info["budget_spent"]:
        print(f"nothing trained: {info['budget_spent']}")
    print(f"curves: python -m experiments.report_training {hc.runtime.output_dir}")
    return float(info["best_success"])


if __name__ == "__main__":
    main()
