"""Build one planner's waypoint graph of a layout, evaluate it and draw it.

``python -m experiments.plan +planner=convex maze=classic`` writes ``graph.png``,
``graph.json`` and ``metrics.json`` (the evaluation plus the planner's stats) into the Hydra run
directory and returns the pair success.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import planners
from maze import Maze, load_maze
from maze.render import graph_png

log = logging.getLogger(__name__)


def load_layout(cfg: DictConfig) -> Maze:
    """The layout a ``maze`` config group entry names (a built-in name or ``file`` + path)."""
    if cfg.name == "file":
        return Maze.from_file(cfg.path)
    return load_maze(cfg.path if cfg.get("path") else cfg.name)


@hydra.main(version_base="1.3", config_path="../configs", config_name="plan")
def main(cfg: DictConfig) -> float:
    if "planner" not in cfg:
        raise ValueError("no planner chosen: add one, e.g. +planner=convex "
                         f"(known: {', '.join(planners.available())})")
    out = Path(HydraConfig.get().runtime.output_dir)
    maze = load_layout(cfg.maze)
    params = OmegaConf.to_container(cfg.planner, resolve=True)
    name = params.pop("name")
    graph = planners.build(name, maze, clearance=cfg.get("clearance"),
                           hole_clearance=cfg.get("hole_clearance"), seed=cfg.seed, **params)
    metrics = planners.evaluate(graph, maze, n_pairs=cfg.n_pairs, seed=cfg.seed)
    planned = None
    if maze.start_xy is not None and maze.goal_xy is not None:
        try:
            planned = graph.plan(maze.start_xy, maze.goal_xy)
        except planners.NoPath as exc:
            log.warning("no plan from start to goal: %s", exc)
    graph_png(graph, maze, out / "graph.png", planned=planned)
    graph.save(out / "graph.json")
    stats = {k: v for k, v in graph.stats.items()}
    (out / "metrics.json").write_text(json.dumps({**metrics, "stats": stats}, indent=2) + "\n")
    log.info("%s on %s: %s", name, maze.name, json.dumps(metrics))
    return float(metrics["pair_success"])


if __name__ == "__main__":
    main()
