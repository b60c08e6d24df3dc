"""The main run: ``python -m experiments.run [maze=...] [controller=...] [sim=...] [+planner=...]``.

Builds the layout, the env (ball preset and actuator from ``sim``), the low-level controller and,
with ``+planner=<name>``, the planner's waypoint graph; runs ``episodes`` episodes with a plan
follower and writes into the run directory:

- ``metrics.json``: per episode success, time to goal (simulated s), path length (m), wall hits,
  replans, falls, arrival speed (m/s), planner stats; and a summary;
- ``trajectory.png``: planned path, waypoints and executed path over the layout (start red, goal
  green), one panel per episode, as in the reference's figures 4.8, 4.10 and 4.11;
- ``episode.mp4`` with ``video=true``;
- TensorBoard scalars (``run/...`` per episode, ``eval/...`` summary) under
  ``tb/<maze>-<planner>-<controller>-s<seed>/``, and the config with the summary in the
  HParams plugin (:mod:`experiments.tensorboard`).

Every file appears complete or not at all (:mod:`experiments.io`), ``metrics.json`` last; its
wall-clock figures (set-up, graph build, solver times) go to ``timings.json``, so that the same
seed gives bitwise the same ``metrics.json`` on an idle or a busy machine. A run that fails while
writing (a full disk) takes its files away again and leaves ``error.txt``.

The config is checked before anything is built (:func:`check_config`): a bad value (``episodes=0``,
``seed=abc``, ``maze=file`` without ``maze.path``) fails in one line naming the key, and no
``metrics.json`` is written, so ``experiments.report`` lists the run as failed.

``controller=external controller._target_=<module.Class>`` runs any importable policy (an
object with ``reset(obs)`` and ``act(obs, target_xy)``) as the low level, behind a planner or
not; further ``+controller.<key>=<value>`` options go to its constructor.

The library behind this command (layouts, env, controller and graph from the config, the
episodes, the files: :func:`run`) is :mod:`experiments.runner`; this module is the command line.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from experiments.config import one_line_errors
from experiments.runner import (
    VIDEO_EVERY,
    VIDEO_FPS,
    build_controller,
    build_env,
    build_graph,
    check_config,
    draw_trajectories,
    layout_path,
    load_layout,
    run,
    split_timings,
    write_results,
)

# The library of this command is experiments.runner; its names are re-exported here for code
# that imported them from this entry point.
__all__ = ["VIDEO_EVERY", "VIDEO_FPS", "build_controller", "build_env", "build_graph",
           "check_config", "draw_trajectories", "layout_path", "load_layout", "main", "run",
           "split_timings", "write_results"]


@hydra.main(version_base="1.3", config_path="../configs", config_name="run")
def main(cfg: DictConfig) -> None:
    with one_line_errors():
        run(cfg)


if __name__ == "__main__":
    main()
