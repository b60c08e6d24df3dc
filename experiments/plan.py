"""Build one planner's waypoint graph of a layout, evaluate it and draw it.

``python -m experiments.plan +planner=convex maze=classic`` writes ``graph.png``,
``graph.json`` and ``metrics.json`` (the evaluation plus the planner's stats) into its run folder
``outputs/plan/<time>-<pid>/`` (beside ``outputs/run/`` and ``outputs/train/``), prints where, and
returns the pair success.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import planners
from experiments.config import ConfigError, integer, number
from experiments.io import atomic_file, write_text
from experiments.runner import layout_path
from maze import Maze

log = logging.getLogger(__name__)


def load_layout(cfg: DictConfig) -> Maze:
    """The layout a ``maze`` config group entry names (a built-in name or ``file`` + path).

    Raises:
        ConfigError: ``maze=file`` without ``maze.path``, or a path with no file.
    """
    path = layout_path(cfg)
    if path is None:
        return Maze.named(str(cfg.name))
    if not Path(path).is_file():
        raise ConfigError(f"maze.path: no layout file at {path}")
    return Maze.from_file(path)


def check_config(cfg: DictConfig) -> None:
    """Checks a ``plan`` config before anything is built.

    Raises:
        ConfigError: no planner, or a bad ``seed`` / ``n_pairs`` / ``clearance`` /
            ``hole_clearance`` (named; null clearances take the planners' defaults).
    """
    if cfg.get("planner") is None:
        raise ConfigError("no planner chosen: add one, e.g. +planner=convex "
                          f"(known: {', '.join(planners.available())})")
    integer(cfg, "seed", low=0)
    integer(cfg, "n_pairs", low=1)
    number(cfg, "clearance", low=0.0, strict_low=True, allow_none=True)
    number(cfg, "hole_clearance", low=0.0, allow_none=True)
    number(cfg, "planner.clearance", low=0.0, strict_low=True, allow_none=True, default=None)
    number(cfg, "planner.hole_clearance", low=0.0, allow_none=True, default=None)


def plan(cfg: DictConfig, out_dir: str | Path) -> dict:
    """Builds, evaluates and draws the graph of ``cfg`` into ``out_dir``; returns the metrics."""
    from maze.render import graph_png

    check_config(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    maze = load_layout(cfg.maze)
    params = OmegaConf.to_container(cfg.planner, resolve=True)
    name = params.pop("name")
    # planner.clearance=... (the planner's own key) or the top-level clearance=...
    clearance = params.pop("clearance", None)
    hole_clearance = params.pop("hole_clearance", None)
    graph = planners.build(name, maze,
                           clearance=cfg.get("clearance") if clearance is None else clearance,
                           hole_clearance=cfg.get("hole_clearance") if hole_clearance is None
                           else hole_clearance, seed=int(cfg.seed), **params)
    metrics = planners.evaluate(graph, maze, n_pairs=int(cfg.n_pairs), seed=int(cfg.seed))
    planned = None
    if maze.start_xy is not None and maze.goal_xy is not None:
        try:
            planned = graph.plan(maze.start_xy, maze.goal_xy)
        except planners.NoPath as exc:
            log.warning("no plan from start to goal: %s", exc)
    # Each file complete or not at all, metrics.json (the mark of a finished plan) last.
    with atomic_file(out / "graph.png", by_name=True) as tmp:
        graph_png(graph, maze, tmp, planned=planned)
    write_text(out / "graph.json", json.dumps(graph.to_dict()))
    stats = {k: v for k, v in graph.stats.items()}
    write_text(out / "metrics.json",
               json.dumps({**metrics, "stats": stats}, indent=2, default=float) + "\n")
    log.info("%s on %s: %s", name, maze.name, json.dumps(metrics))
    return metrics


@hydra.main(version_base="1.3", config_path="../configs", config_name="plan")
def main(cfg: DictConfig) -> float:
    out = Path(HydraConfig.get().runtime.output_dir)
    metrics = plan(cfg, out)
    print(f"{metrics['planner']} on {metrics['maze']}: {metrics['nodes']} nodes, pair success "
          f"{metrics['pair_success']:.0%}, path ratio {metrics['path_ratio']:.3f}")
    for name in ("graph.png", "graph.json", "metrics.json"):
        print(f"{name:13s} {out / name}")
    return float(metrics["pair_success"])


if __name__ == "__main__":
    main()
