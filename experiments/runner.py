"""The run library behind ``python -m experiments.run``: a ``run`` config to episodes and files.

From a composed ``run`` config it reads the layout (:func:`load_layout`, :func:`layout_path`),
checks the options (:func:`check_config`), builds the env, the low level and the planner's graph
(:func:`build_env`, :func:`build_controller`, :func:`build_graph`), runs the episodes through the
evaluation library (:func:`run`) and writes a run's files, each complete or not at all,
``metrics.json`` last (:func:`write_results`, :func:`split_timings`). The command line is
:mod:`experiments.run`; other commands, benchmarks and tests call these functions.
"""

from __future__ import annotations

import inspect
import json
import logging
import math
import time
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from experiments.config import ConfigError, boolean, integer, number
from experiments.config import value as config_value

log = logging.getLogger(__name__)

VIDEO_EVERY = 4  # env steps per video frame
VIDEO_FPS = 25  # real time at dt = 0.01 s


def load_layout(cfg_maze: DictConfig):
    """The layout of a ``maze`` config group entry (``name`` and optional ``path``).

    Raises:
        ConfigError: ``maze=file`` without ``maze.path``.
    """
    from maze import Maze

    path = layout_path(cfg_maze)
    if cfg_maze.get("name") == "image":  # a camera's picture of a board (configs/maze/image.yaml)
        from vision import map_from_file

        return map_from_file(path, size=tuple(cfg_maze.size),
                             wall_height=float(cfg_maze.get("wall_height", 0.012)))
    if path is not None:
        return Maze.from_file(path)
    return Maze.named(str(cfg_maze.name))


def layout_path(cfg_maze: DictConfig) -> str | None:
    """The absolute layout file of a ``maze`` config entry, or None for a built-in name.

    Raises:
        ConfigError: ``maze=file`` without ``maze.path`` (the message shows the override).
    """
    if OmegaConf.is_missing(cfg_maze, "path") or (
            cfg_maze.get("name") == "file" and not cfg_maze.get("path")):
        raise ConfigError("maze=file needs maze.path=<file> (a .txt, .npy or .png layout, or a "
                          ".yaml board)")
    path = cfg_maze.get("path")
    return hydra.utils.to_absolute_path(str(path)) if path else None


def check_config(cfg: DictConfig) -> None:
    """Checks the options of a ``run`` config before anything is built.

    Raises:
        ConfigError: naming the key and the bad value.
    """
    integer(cfg, "episodes", low=1)
    integer(cfg, "seed", low=0)
    integer(cfg, "max_steps", low=1)
    number(cfg, "goal_tolerance", low=0.0, strict_low=True)
    number(cfg, "start_jitter", low=0.0, default=0.0)
    for key in ("random_start_goal", "video", "progress"):
        boolean(cfg, key, default=False)
    integer(cfg, "video_size", low=16, high=4096, default=256)
    number(cfg, "sim.max_tilt_deg", low=0.0, high=10.0, strict_low=True)
    if cfg.get("planner") is not None:
        number(cfg, "planner.clearance", low=0.0, strict_low=True, allow_none=True, default=None)
        number(cfg, "planner.hole_clearance", low=0.0, allow_none=True, default=None)
    path = layout_path(cfg.maze)
    if path is not None and not Path(path).is_file():
        raise ConfigError(f"maze.path: no layout file at {path}")
    if not isinstance(config_value(cfg, "controller.name"), str):
        raise ConfigError(f"controller.name: must be a controller name, got "
                          f"{cfg.controller.name!r}")
    if cfg.controller.get("name") == "external" or "_target_" in cfg.controller:
        config_value(cfg, "controller._target_")  # `???` until given: a ConfigError naming the key
    from controllers import PlanFollower

    params = inspect.signature(PlanFollower.__init__).parameters
    settable = sorted(k for k, p in params.items() if k not in (
        "self", "maze", "planner", "low", "env", "ball_radius", "dt", "goal_tolerance")
        and isinstance(p.default, bool | int | float))
    for key, v in _plain(cfg.get("follow")).items():
        if key not in settable:
            raise ConfigError(f"follow.{key}: unknown option; known: {', '.join(settable)}")
        if isinstance(params[key].default, bool):
            if not isinstance(v, bool):
                raise ConfigError(f"follow.{key}: must be true or false, got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                or v < 0:
            raise ConfigError(f"follow.{key}: must be a non-negative finite number, got {v!r}")


def build_controller(cfg: DictConfig, env):
    """The low level of ``cfg.controller``: one of ours by name, or an external policy.

    An entry with ``_target_`` (``controller=external controller._target_=my_pkg.MyPolicy``) is
    built by calling that importable class or function with the entry's other keys (and
    ``env=env`` when it takes an ``env`` argument); it must have ``reset(obs)`` and
    ``act(obs, target_xy)``.

    Raises:
        ConfigError: an external target that cannot be imported or built, or that lacks
            ``reset`` / ``act``.
    """
    from controllers import make_controller

    params = OmegaConf.to_container(cfg.controller, resolve=True)
    name = params.pop("name")
    target = params.pop("_target_", None)
    if target is None:
        return make_controller(name, env=env, **params)
    try:
        factory = hydra.utils.get_object(str(target))
    except Exception as exc:  # Hydra wraps import errors in its own types
        # Hydra's first line is "Error loading '<target>':"; the cause follows it.
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        cause = "; ".join(lines[1:]) or (lines[0] if lines else type(exc).__name__)
        raise ConfigError(f"controller._target_={target}: cannot import it ({cause})") from exc
    if not callable(factory):
        raise ConfigError(f"controller._target_={target}: not a class or function")
    try:
        takes_env = "env" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        takes_env = False
    try:
        low = factory(**params, **({"env": env} if takes_env else {}))
    except TypeError as exc:
        raise ConfigError(f"controller._target_={target}: cannot build it with "
                          f"{sorted(params)} ({exc})") from exc
    for method in ("reset", "act"):
        if not callable(getattr(low, method, None)):
            raise ConfigError(f"controller._target_={target}: the policy has no {method}() "
                              f"method (a low level needs reset(obs) and act(obs, target_xy))")
    return low


def build_env(cfg: DictConfig, maze):
    """The ``Labyrinth-v0`` env of the ``sim`` config (plain arguments only)."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)

    sim = cfg.sim
    return gym.make(
        "Labyrinth-v0", maze=maze, ball=str(sim.ball), actuator=str(sim.actuator),
        max_tilt_deg=float(sim.max_tilt_deg), max_steps=int(cfg.max_steps),
        goal_tolerance=float(cfg.goal_tolerance),
        render_mode="rgb_array" if cfg.get("video") else None,
        render_size=(int(cfg.get("video_size", 256)),) * 2,
        board_kwargs=_plain(sim.get("board")),
        perturb=_plain(sim.get("perturb")),  # maze.perturb: null entries are nominal
    )


def build_graph(cfg: DictConfig, maze, ball_radius: float):
    """The planner's waypoint graph, or None without ``+planner`` (clearances: the layout's
    rule for the ball, :meth:`maze.Maze.clearances`, unless the planner config sets them)."""
    if cfg.get("planner") is None:
        return None
    import planners
    from experiments.evaluation import build_graph as graph_of

    params = OmegaConf.to_container(cfg.planner, resolve=True)
    name = params.pop("name")
    known = planners.available()
    if name not in known:
        raise ValueError(f"unknown planner {name!r}; known: {', '.join(known)}")
    return graph_of(name, maze, ball_radius, seed=int(cfg.seed), params=params)


def draw_trajectories(path: Path, maze, graph, records: list[dict], episodes: list) -> Path:
    """``trajectory.png``: per episode, graph, plan, waypoints and executed path coloured by
    speed, wall hits and falls marked (:func:`experiments.charts.run_trajectories`)."""
    from experiments.charts import run_trajectories

    tracks = [{"paths": e.paths, "executed": e.executed, "speeds": e.speeds,
               "events": e.events} for e in episodes]
    return run_trajectories(path, maze, graph, records, tracks)


def _print_table(rows: list[dict], summary: dict) -> None:
    course = any("course_passed" in e for e in rows)
    head = f"{'ep':>3} {'success':>7} {'time_s':>7} {'path_m':>7} {'hits':>5} {'replans':>7} " \
           f"{'falls':>5} {'holes':>5} {'arr_mps':>7}{'  course':>9}  reason"
    print(head)
    print("-" * len(head))

    def f(v, fmt):
        return format(v, fmt) if v is not None else "-"

    for e in rows:
        passed = (f"{e['course_passed']}/{e['course_waypoints']}" if course
                  and "course_passed" in e else "-")
        print(f"{e['episode']:>3} {str(e['success']):>7} {f(e['time_to_goal_s'], '7.2f')} "
              f"{e['path_length_m']:7.3f} {e['wall_hits']:5d} {e['replans']:7d} {e['falls']:5d} "
              f"{e.get('holes', 0):5d} {f(e['arrival_speed_mps'], '7.3f')} {passed:>8}  "
              f"{e['reason'] or ''}")
    print(f"success {summary['success_rate']:.0%}, median time to goal "
          f"{f(summary['median_time_to_goal_s'], '.2f')} s, wall hits {summary['wall_hits']}, "
          f"replans {summary['replans']}, falls {summary['falls']}"
          + (f", solver fallbacks {summary['fallbacks']}" if summary.get("fallbacks") else ""))


def run(cfg: DictConfig, out_dir: str | Path | None = None, verbose: bool = True) -> dict:
    """Run the episodes of ``cfg``; write metrics, pictures and scalars into ``out_dir``.

    The episodes go through the evaluation library (:func:`experiments.evaluation.run_episode`,
    :func:`~experiments.evaluation.summarize`), the same loop and summary every benchmark uses.

    Args:
        cfg: a composed ``run`` config.
        out_dir: output folder; default Hydra's run directory.
        verbose: print the summary table and where the files are.

    Returns:
        The ``metrics.json`` content: ``config``, ``planner``, ``episodes`` and ``summary``.
    """
    from torch.utils.tensorboard import SummaryWriter
    from tqdm.auto import tqdm

    from controllers import PlanFollower
    from experiments.evaluation import episode_options, run_episode, summarize

    check_config(cfg)
    if out_dir is None:
        from hydra.core.hydra_config import HydraConfig

        out_dir = HydraConfig.get().runtime.output_dir
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed = int(cfg.seed)
    maze = load_layout(cfg.maze)
    env = build_env(cfg, maze)
    try:
        ctl_name = str(cfg.controller.name)
        t0 = time.perf_counter()
        low = build_controller(cfg, env)
        ctl_time = time.perf_counter() - t0
        radius = float(env.unwrapped.board.ball.radius)
        t0 = time.perf_counter()
        graph = build_graph(cfg, maze, radius)
        planner_info = None
        if graph is not None:
            planner_info = {"name": str(cfg.planner.name), "nodes": int(len(graph.nodes)),
                            "edges": int(len(graph.edges)), "build_s": time.perf_counter() - t0,
                            "stats": json.loads(json.dumps(graph.stats, default=float))}
        follow = _plain(cfg.get("follow"))
        follower = PlanFollower(maze=maze, planner=graph, low=low,
                                goal_tolerance=float(cfg.goal_tolerance), ball_radius=radius,
                                dt=float(env.unwrapped.dt), **follow)
        rng = np.random.default_rng(seed)
        from experiments.tensorboard import run_name

        tb_dir = out / "tb" / run_name(cfg)
        writer = SummaryWriter(str(tb_dir))
        writer.add_text("run/config", "```\n" + OmegaConf.to_yaml(cfg) + "\n```")
        records, episodes, frames = [], [], []
        bar = tqdm(range(int(cfg.episodes)), desc=f"{maze.name}/{ctl_name}",
                   disable=not cfg.get("progress", True), leave=False)
        for i in bar:
            options = episode_options(env, maze, rng, bool(cfg.random_start_goal),
                                      float(cfg.get("start_jitter", 0.0)))
            want_video = bool(cfg.get("video")) and i == 0
            epi = run_episode(env, follower, options, seed + i, video=want_video,
                              video_every=VIDEO_EVERY)
            rec = epi.record
            rec["episode"] = i
            records.append(rec)
            episodes.append(epi)
            frames += epi.frames
            for key in ("success", "wall_hits", "replans", "falls", "path_length_m"):
                writer.add_scalar(f"run/{key}", float(rec[key]), i)
            for key in ("time_to_goal_s", "arrival_speed_mps"):
                if rec[key] is not None:
                    writer.add_scalar(f"run/{key}", rec[key], i)
            bar.set_postfix(success=rec["success"])
        summary = summarize(records)
        for key, value in summary.items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                writer.add_scalar(f"eval/{key}", float(value), 0)
        writer.close()
        from experiments.tensorboard import hparams, write_hparams

        write_hparams(tb_dir, hparams(cfg), summary)
    finally:
        env.close()
    result = {
        "config": OmegaConf.to_container(cfg, resolve=True),
        "layout": maze.name, "controller": ctl_name, "controller_setup_s": ctl_time,
        "planner": planner_info, "episodes": records, "summary": summary,
    }
    result, timings = split_timings(result, low)
    picture, video_path = write_results(
        out, result, timings, lambda p: draw_trajectories(p, maze, graph, records, episodes),
        frames)
    if verbose:
        print(f"{maze.name} | controller {ctl_name} | planner "
              f"{planner_info['name'] if planner_info else 'none (flat)'} | sim {cfg.sim.ball}")
        _print_table(records, summary)
        if graph is not None:
            from planners.course import describe_repairs

            for line in describe_repairs(graph.stats):
                print(line)
        print(f"metrics:    {out / 'metrics.json'}")
        print(f"trajectory: {picture}")
        if video_path is not None:
            print(f"video:      {video_path}")
        print(f"tensorboard --logdir {out / 'tb'}")
    return result


def split_timings(result: dict[str, Any], low) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(metrics, timings)``: the wall-clock figures of a run (set-up, graph build, solver
    times) apart from its results, so that ``metrics.json`` is bitwise the same for the same
    seed on an idle or a busy machine; the controller's solver counters (solves, fallbacks to
    its backup law) stay in the metrics as ``controller_stats``."""
    metrics = dict(result)
    timings: dict[str, Any] = {"controller_setup_s": metrics.pop("controller_setup_s", None)}
    planner = metrics.get("planner")
    if planner is not None:
        planner = dict(planner)
        stats = dict(planner.get("stats") or {})
        timings["planner_build_s"] = planner.pop("build_s", None)
        timings["planner_stats"] = {k: stats.pop(k) for k in list(stats) if "time" in k}
        planner["stats"] = stats
        metrics["planner"] = planner
    solver = getattr(low, "solve_time_stats", None)
    if isinstance(solver, dict):
        metrics["controller_stats"] = {k: v for k, v in solver.items()
                                       if k in ("solves", "fallbacks")}
        timings["controller_solve"] = {k: v for k, v in solver.items()
                                       if k not in ("solves", "fallbacks")}
    return metrics, timings


def write_results(out: Path, metrics: dict, timings: dict, draw, frames: list
                  ) -> tuple[Path, Path | None]:
    """Writes a run's files, each atomically, ``metrics.json`` last: the pictures, the video,
    ``timings.json``, then ``metrics.json``, the mark of a complete run. When a write fails (a
    full disk) the files already in place are taken away, ``error.txt`` says why and the error
    is raised, so ``experiments.report`` counts the run as failed, never as a success.

    Args:
        out: the run folder.
        metrics: the ``metrics.json`` content.
        timings: the ``timings.json`` content (wall-clock figures).
        draw: ``draw(path)`` writes ``trajectory.png`` at ``path``.
        frames: video frames (none: no video).

    Returns:
        The picture and the video (or None).
    """
    from experiments.io import atomic_file, discard, write_error, write_json

    done: list[Path] = []
    try:
        picture = out / "trajectory.png"
        with atomic_file(picture, by_name=True) as tmp:
            draw(tmp)
        done.append(picture)
        video_path = None
        if frames:
            from maze.render import write_video

            video_path = out / "episode.mp4"
            with atomic_file(video_path, by_name=True) as tmp:
                write_video(frames, tmp, fps=VIDEO_FPS)
            done.append(video_path)
        done.append(write_json(out / "timings.json", timings))
        write_json(out / "metrics.json", metrics)
    except Exception as exc:
        discard(done)
        write_error(out, exc)
        raise
    return picture, video_path


def _plain(node) -> dict:
    """A config mapping (or None) as a plain dict."""
    return {} if node is None else dict(OmegaConf.to_container(node, resolve=True))
