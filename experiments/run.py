"""The main run: ``python -m experiments.run [maze=...] [controller=...] [sim=...] [+planner=...]``.

Builds the layout, the env (ball preset and actuator from ``sim``), the low-level controller and,
with ``+planner=<name>``, the planner's waypoint graph; runs ``episodes`` episodes with a plan
follower and writes into the run directory:

- ``metrics.json``: per episode success, time to goal (simulated s), path length (m), wall hits,
  replans, falls, arrival speed (m/s), planner stats; and a summary;
- ``trajectory.png``: planned path, waypoints and executed path over the layout (start red, goal
  green), one panel per episode, as in the reference's figures 4.8, 4.10 and 4.11;
- ``episode.mp4`` with ``video=true``;
- TensorBoard scalars (``run/...`` per episode, ``eval/...`` summary) under ``tb/``.

The config is checked before anything is built (:func:`check_config`): a bad value (``episodes=0``,
``seed=abc``, ``maze=file`` without ``maze.path``) fails in one line naming the key, and no
``metrics.json`` is written, so ``experiments.report`` lists the run as failed.

``controller=external controller._target_=<module.Class>`` runs any importable policy (an
object with ``reset(obs)`` and ``act(obs, target_xy)``) as the low level, behind a planner or
not; further ``+controller.<key>=<value>`` options go to its constructor.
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
        from maze.vision import map_from_file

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
        raise ConfigError("maze=file needs maze.path=<file> (a .txt, .npy or .png layout)")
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
        raise ConfigError(f"controller._target_={target}: cannot import it "
                          f"({str(exc).splitlines()[0]})") from exc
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
    """The planner's waypoint graph, or None without ``+planner``."""
    if cfg.get("planner") is None:
        return None
    import planners

    params = OmegaConf.to_container(cfg.planner, resolve=True)
    name = params.pop("name")
    known = planners.available()
    if name not in known:
        raise ValueError(f"unknown planner {name!r}; known: {', '.join(known)}")
    from maze.geometry import default_clearance

    clearance = params.pop("clearance", None)
    clearance = (default_clearance(ball_radius, maze.margin) if clearance is None
                 else float(clearance))
    hole_clearance = params.pop("hole_clearance", None)
    return planners.build(name, maze, clearance=clearance, hole_clearance=hole_clearance,
                          seed=int(cfg.seed), **params)


def _episode_options(env, maze, rng: np.random.Generator, random_start_goal: bool,
                     start_jitter: float = 0.0) -> dict | None:
    """Start and goal of one episode (world metres), or None for the env's own choice.

    On a layout with a fixed start and goal the ball is placed at the start (the nearest point
    where it fits) moved by up to ``start_jitter`` metres on each axis, as a hand places it, so
    that episodes differ. Otherwise both are drawn with ``rng`` where the ball fits, the goal in
    the start's region.
    """
    base = env.unwrapped
    if not random_start_goal and maze.start_xy is not None and maze.goal_xy is not None:
        start = base.fit_point(maze.start_xy)
        if start_jitter > 0:
            moved = start + rng.uniform(-start_jitter, start_jitter, size=2)
            if maze.fits(moved, base.place_clearance, base.place_hole_clearance):
                start = moved
        return {"start": start, "goal": base.fit_point(maze.goal_xy)}
    start = base.free_point(rng)
    goal = start
    for _ in range(100):
        goal = base.free_point(rng, near=start)
        if np.linalg.norm(goal - start) > 2 * base.goal_tolerance:
            break
    return {"start": start, "goal": goal}


COURSE_GATE = 0.02  # m: a course waypoint is passed when the ball comes this close to it


def course_progress(course: np.ndarray, executed: np.ndarray, gate: float = COURSE_GATE) -> int:
    """How many of a course's waypoints the ball passed in order: the next waypoint counts once
    the ball comes within ``gate`` metres of it (the start counts as passed)."""
    passed = 0
    for p in executed:
        while passed < len(course) and np.hypot(*(p - course[passed])) <= gate:
            passed += 1
    return passed


def run_episode(env, follower, options: dict | None, seed: int,
                video: bool = False, speeds: list | None = None
                ) -> tuple[dict[str, Any], list[np.ndarray]]:
    """One episode of the follower; returns its metrics and video frames.

    On a layout with a course, the record also counts the course waypoints passed in order
    (``course_passed`` of ``course_waypoints``) and the holes fallen into. ``speeds``, a list,
    receives the ball's speed after each step.
    """
    import planners

    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    rec: dict[str, Any] = {
        "start": [float(v) for v in base.start], "goal": [float(v) for v in base.goal],
        "success": False, "time_to_goal_s": None, "steps": 0, "path_length_m": 0.0,
        "wall_hits": 0, "replans": 0, "falls": 0, "arrival_speed_mps": None, "reason": None,
    }
    try:
        follower.reset(obs)
    except (planners.NoPath, ValueError) as exc:
        rec["reason"] = f"no plan: {exc}"
        return rec, []
    frames = [env.render()] if video else []
    info: dict | None = None
    terminated = truncated = False
    while not (terminated or truncated):
        action = follower.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        if speeds is not None:
            speeds.append(float(info["speed"]))
        if video and info["steps"] % VIDEO_EVERY == 0:
            frames.append(env.render())
    ex = np.vstack([follower.executed, np.asarray(obs["achieved_goal"], float)[None]])
    rec.update(
        success=bool(info["is_success"]), steps=int(info["steps"]),
        path_length_m=float(np.linalg.norm(np.diff(ex, axis=0), axis=1).sum()),
        wall_hits=int(info["collisions"]), replans=int(follower.replans),
        falls=int(info["fell"] or info["hole"]),
        planned_length_m=float(np.linalg.norm(np.diff(follower.paths[0], axis=0), axis=1).sum()),
        waypoints=int(len(follower.paths[0])), replan_reasons=list(follower.replan_reasons),
        holes=int(info["hole"]),
    )
    course = base.maze.course
    if course is not None:
        rec["course_waypoints"] = int(len(course))
        rec["course_passed"] = course_progress(course, ex)
    if rec["success"]:
        rec["time_to_goal_s"] = info["steps"] * base.dt
        rec["arrival_speed_mps"] = float(info["speed"])
    else:
        rec["reason"] = "fell" if info["fell"] else "hole" if info["hole"] else "time limit"
    return rec, frames


def summarize(episodes: list[dict]) -> dict[str, Any]:
    """Success rate, medians over successful episodes, totals."""
    ok = [e for e in episodes if e["success"]]

    def median(key: str) -> float | None:
        vals = [e[key] for e in ok if e[key] is not None]
        return float(np.median(vals)) if vals else None

    return {
        "episodes": len(episodes),
        "success_rate": float(np.mean([e["success"] for e in episodes])) if episodes else 0.0,
        "median_time_to_goal_s": median("time_to_goal_s"),
        "median_path_length_m": median("path_length_m"),
        "median_arrival_speed_mps": median("arrival_speed_mps"),
        "wall_hits": int(sum(e["wall_hits"] for e in episodes)),
        "replans": int(sum(e["replans"] for e in episodes)),
        "falls": int(sum(e["falls"] for e in episodes)),
        "failures": [e["reason"] for e in episodes if not e["success"]],
    }


def draw_trajectories(path: Path, maze, graph, episodes: list[dict], tracks: list[dict]) -> Path:
    """``trajectory.png``: per episode, graph, plan, waypoints and executed path
    (:func:`maze.charts.run_trajectories`)."""
    from maze.charts import run_trajectories

    return run_trajectories(path, maze, graph, episodes, tracks)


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
          f"replans {summary['replans']}, falls {summary['falls']}")


def run(cfg: DictConfig, out_dir: str | Path | None = None, verbose: bool = True) -> dict:
    """Run the episodes of ``cfg``; write metrics, pictures and scalars into ``out_dir``.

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
        writer = SummaryWriter(str(out / "tb"))
        writer.add_text("run/config", "```\n" + OmegaConf.to_yaml(cfg) + "\n```")
        episodes, tracks, frames = [], [], []
        bar = tqdm(range(int(cfg.episodes)), desc=f"{maze.name}/{ctl_name}",
                   disable=not cfg.get("progress", True), leave=False)
        for i in bar:
            options = _episode_options(env, maze, rng, bool(cfg.random_start_goal),
                                       float(cfg.get("start_jitter", 0.0)))
            want_video = bool(cfg.get("video")) and i == 0
            speeds: list[float] = []
            rec, ep_frames = run_episode(env, follower, options, seed + i, video=want_video,
                                         speeds=speeds)
            rec["episode"] = i
            episodes.append(rec)
            tracks.append({"paths": list(follower.paths), "executed": follower.executed,
                           "speeds": np.asarray(speeds)})
            frames += ep_frames
            for key in ("success", "wall_hits", "replans", "falls", "path_length_m"):
                writer.add_scalar(f"run/{key}", float(rec[key]), i)
            for key in ("time_to_goal_s", "arrival_speed_mps"):
                if rec[key] is not None:
                    writer.add_scalar(f"run/{key}", rec[key], i)
            bar.set_postfix(success=rec["success"])
        summary = summarize(episodes)
        for key, value in summary.items():
            if isinstance(value, int | float) and value is not None:
                writer.add_scalar(f"eval/{key}", float(value), 0)
        writer.close()
    finally:
        env.close()
    result = {
        "config": OmegaConf.to_container(cfg, resolve=True),
        "layout": maze.name, "controller": ctl_name, "controller_setup_s": ctl_time,
        "planner": planner_info, "episodes": episodes, "summary": summary,
    }
    (out / "metrics.json").write_text(json.dumps(result, indent=2, default=_json_default))
    picture = draw_trajectories(out / "trajectory.png", maze, graph, episodes, tracks)
    video_path = None
    if frames:
        from maze.render import write_video

        video_path = write_video(frames, out / "episode.mp4", fps=VIDEO_FPS)
    if verbose:
        print(f"{maze.name} | controller {ctl_name} | planner "
              f"{planner_info['name'] if planner_info else 'none (flat)'} | sim {cfg.sim.ball}")
        _print_table(episodes, summary)
        print(f"metrics:    {out / 'metrics.json'}")
        print(f"trajectory: {picture}")
        if video_path is not None:
            print(f"video:      {video_path}")
        print(f"tensorboard --logdir {out / 'tb'}")
    return result


def _plain(node) -> dict:
    """A config mapping (or None) as a plain dict."""
    return {} if node is None else dict(OmegaConf.to_container(node, resolve=True))


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)


@hydra.main(version_base="1.3", config_path="../configs", config_name="run")
def main(cfg: DictConfig) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
