"""Benchmark of seeing the board: ``python -m experiments.bench vision [--quick] [--layouts a,b]
[--families boards,hard] [--poses N] [--pairs N] [--holes] [--closed-loop] [--pictures DIR]``.

On the real-size boards of the suite (family ``boards``, and ``hard`` where the suite has it;
or ``--layouts``), each seen from ``N`` camera poses (default 3 of 5: tilts of 4-12 degrees from
several sides, offsets, rolls; the fifth has a lens with barrel distortion that the map undoes
with the camera's calibration), through a camera modelled as a real one
(:data:`MAP_CAMERA`: 1280 x 960, 3 x 3 rays per pixel averaged as a sensor integrates light, a
Gaussian lens blur of 0.7 px, read noise of 1.5 grey levels and photon noise of variance
0.08 x the level, seeded):

- **walls**: the seen walls' outline against the true one (:func:`vision.accuracy.edge_errors`):
  mean and worst (the Hausdorff distance of the outlines) wall-edge error;
- **holes**: each true hole's centre and radius error (:func:`vision.accuracy.hole_errors`;
  ``--holes`` prints every hole), phantom holes;
- **plans**: ``--pairs`` (default 50) start-goal pairs per map, some across the course's narrow
  passages, planned on the seen map with 0.2 mm of clearance beyond the physical rule and
  checked on the true board (:func:`vision.accuracy.plan_validity`);
- **env.render()**: the default straight-down picture (256 x 256) of boards large and small:
  the frame's corners inside the picture, all eight markers found, the map accepted;
- with ``--closed-loop``, the tracking and closed-loop figures (320 x 240 frames at 60 Hz, one
  frame late, ``mpc + convex`` from pixels against the true state);
- the perception step's speed against the camera's 60 Hz.

Every figure is printed next to its target with PASS or MISS, with the CPU time of each map and
the machine's load; the exit status is 0 when all pass.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from dataclasses import dataclass

import numpy as np

# A camera as a real one: area integration, a lens's blur, read and photon noise.
MAP_CAMERA = {"width": 1280, "height": 960, "supersample": 3, "blur": 0.7, "noise": 1.5,
              "shot_noise": 0.08}
TRACK_CAMERA = {"width": 320, "height": 240}  # for a board of up to TRACK_SPAN metres
TRACK_SPAN = 0.3  # m: larger boards get a camera of proportionally more pixels (same mm/px)


def track_camera(maze) -> dict:
    """The tracking camera's size for ``maze``: 320 x 240 (about 1.2 mm per pixel) for a board
    of up to 0.3 m, proportionally more pixels for a larger one (the ball must stay a dozen
    pixels wide to be seen between walls)."""
    k = max(1, math.ceil(max(maze.size_m) / TRACK_SPAN - 1e-9))
    return {"width": TRACK_CAMERA["width"] * k, "height": TRACK_CAMERA["height"] * k}
# Camera poses: tilt from the vertical and the side it leans from, a roll, an aim off the centre,
# a field of view; the last has a lens with barrel distortion (undone with its calibration).
POSES = (
    {"tilt_deg": 6.0, "azimuth_deg": -100.0, "roll_deg": 1.0, "aim": (0.004, -0.003)},
    {"tilt_deg": 10.0, "azimuth_deg": 30.0, "roll_deg": -2.0, "aim": (-0.008, 0.005)},
    {"tilt_deg": 4.0, "azimuth_deg": 160.0, "roll_deg": 3.0, "aim": (0.006, 0.008),
     "fov_deg": 50.0},
    {"tilt_deg": 12.0, "azimuth_deg": -60.0, "roll_deg": 0.0, "aim": (0.0, -0.01),
     "fov_deg": 35.0},
    {"tilt_deg": 8.0, "azimuth_deg": 100.0, "roll_deg": -1.0, "fov_deg": 45.0,
     "distortion": (-0.12, 0.03, 0.0, 0.0, 0.0)},
)
TARGETS = {"edge_worst_mm": 0.15, "valid_share": 0.98, "centre_mm": 1.0, "radius_mm": 0.5,
           "pos_median_mm": 1.0, "pos_p99_mm": 3.0, "vel_median_cms": 2.0,
           "success_ratio": 0.9, "fps": 60.0}
PAIRS = 50  # start-goal pairs planned per seen map
EXTRA = 2e-4  # m: clearance the seen map's plans keep beyond the physical rule
RENDER_LAYOUTS = ("wooden", "classic", "large", "small")  # small: a 5 x 5 maze of 2 cm cells



@dataclass
class MapResult:
    """Figures of one map (lengths in metres, times in CPU seconds)."""

    layout: str
    family: str
    pose: int
    edge_mean: float = float("nan")
    edge_worst: float = float("nan")
    edge_where: tuple = (float("nan"), float("nan"))
    holes: object = None
    validity: object = None
    map_cpu_s: float = 0.0
    error: str | None = None


def camera_config(pose: dict, base: dict, **extra):
    from maze.camera import CameraConfig

    return CameraConfig(**{**base, **pose, **extra})


def frame_of(maze, pose: dict, base: dict = MAP_CAMERA):
    """One frame of ``maze`` (ball at rest, goal pad on) and the calibration if a lens."""
    from maze.board import Board

    cfg = camera_config(pose, base)
    with Board(maze, camera=cfg) as board:
        board.reset(board.rest_point(), goal_xy=maze.goal_xy)
        image = board.camera_image()
        calibration = board.camera.calibration() if cfg.distortion else None
    return image, calibration


def measure_map(maze, family: str, k: int, pose: dict, rng: np.random.Generator,
                pairs: int = PAIRS):
    """One map of ``maze`` from pose ``k``: its figures and the seen maze (or None)."""
    from vision import see_board
    from vision.accuracy import edge_errors, hole_errors, plan_validity

    res = MapResult(maze.name, family, k)
    image, calibration = frame_of(maze, pose)
    t0 = time.process_time()
    try:
        seen = see_board(image, maze.size_m, calibration=calibration).maze
    except ValueError as exc:
        res.error = str(exc)
        return res, None
    res.map_cpu_s = time.process_time() - t0
    e = edge_errors(maze, seen)
    res.edge_mean, res.edge_worst, res.edge_where = e.mean, e.worst, tuple(e.where)
    res.holes = hole_errors(maze, seen)
    res.validity = plan_validity(maze, seen, rng, pairs=pairs, extra=EXTRA)
    return res, seen


def render_check(names=RENDER_LAYOUTS, size: tuple[int, int] = (256, 256)) -> list[dict]:
    """``env.render()``'s default picture of each layout: where the frame's corners project,
    how many markers are found, whether the map is accepted and its wall-edge errors."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    from maze import Maze, generate
    from vision import see_board
    from vision.accuracy import edge_errors
    from vision.reference import find_markers

    out = []
    for name in names:
        m = generate("backtracker", 5, 5, seed=0, cell_size=0.02) if name == "small" \
            else Maze.named(name)
        env = gym.make("Labyrinth-v0", maze=m, render_mode="rgb_array", render_size=size)
        env.reset(seed=0)
        frame = env.render()
        env.close()
        row = {"layout": m.name, "size_m": m.size_m, "markers": int(np.isfinite(
            find_markers(frame)[0][:, 0]).sum()), "accepted": False, "corner_px": float("nan")}
        try:
            seen = see_board(frame, m.size_m)
        except ValueError as exc:
            row["error"] = str(exc)
            out.append(row)
            continue
        from maze.geometry import FRAME_THICKNESS

        hw, hh = m.size_m[0] / 2 + FRAME_THICKNESS, m.size_m[1] / 2 + FRAME_THICKNESS
        uv = seen.view.project([[sx * hw, sy * hh, 0.012] for sx, sy in
                                ((1, 1), (-1, 1), (-1, -1), (1, -1))])
        margin = min(uv[:, 0].min(), uv[:, 1].min(), size[0] - 1 - uv[:, 0].max(),
                     size[1] - 1 - uv[:, 1].max())
        e = edge_errors(m, seen.maze)
        row.update(accepted=True, corner_px=float(margin), full=seen.view.full,
                   edge_mean=e.mean, edge_worst=e.worst)
        out.append(row)
    return out


# ---------------------------------------------------------------------------- closed loop
def pick_episode(env, graph, rng: np.random.Generator, tries: int = 200) -> dict:
    """A start and goal at least 5 cm apart where the ball fits, in one free region at the
    plan's clearances, joined by the true map's graph (sometimes the layout's own)."""
    import planners

    base = env.unwrapped
    g = base.maze.geometry
    clearance = base.board.ball.radius + 0.001
    if base.maze.start_xy is not None and base.maze.goal_xy is not None and rng.random() < 0.2:
        start, goal = base.fit_point(base.maze.start_xy), base.fit_point(base.maze.goal_xy)
        try:
            graph.plan(start, goal)
            return {"start": start, "goal": goal}
        except planners.NoPath:
            pass
    regions = g.regions(clearance, 0.001)
    weights = np.array([r.area for r in regions])
    for _ in range(tries):
        region = regions[int(rng.choice(len(regions), p=weights / weights.sum()))]
        start, goal = g.sample_in(rng, region, clearance, 0.001, n=2)
        if np.linalg.norm(goal - start) < 0.05:
            continue
        try:
            graph.plan(start, goal)
        except planners.NoPath:
            continue
        return {"start": start, "goal": goal}
    raise RuntimeError(f"no plannable start and goal found on {base.maze.name}")


def run_from_pixels(maze, seen_maze, camera, options: dict, seed: int = 0,
                    max_steps: int = 3000, low=None, record: bool = False) -> dict:
    """One episode of the hierarchical agent seeing for itself.

    The agent plans on ``seen_maze`` (``PlanFollower(maze=seen_maze, planner="convex",
    low=mpc)``) and acts on the tracked ball (:class:`vision.CameraObservation`); the
    physics is ``maze``'s. The agent gets no wall-contact events (a camera does not see them).

    Args:
        maze: the true board (its physics).
        seen_maze: the map the agent plans on.
        camera: a :class:`maze.camera.CameraConfig` (or a dict of its fields).
        options: ``reset`` options: ``start`` and ``goal`` in metres.
        seed: env seed.
        max_steps: episode limit, steps.
        low: a low-level controller to reuse; None for a fresh ``mpc``.
        record: keep the true and the observed ball path in the result.

    Returns:
        ``success``, ``steps``, ``wall_hits``, ``frames``, ``lost``, position errors (m) and
        velocity errors (m/s) at every step, and with ``record`` the paths ``(T, 2)``.
    """
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    from controllers import PlanFollower, make_controller
    from vision import CameraObservation

    env = CameraObservation(gym.make("Labyrinth-v0", maze=maze, max_episode_steps=max_steps),
                            camera=camera)
    try:
        low = low if low is not None else make_controller("mpc", env=env)
        follower = PlanFollower(maze=seen_maze, planner="convex", low=low)
        obs, info = env.reset(seed=seed, options=options)
        board = env.unwrapped.board
        out = {"pos_err": [], "vel_err": [], "true": [], "seen": [], "plan": None}
        try:
            follower.reset(obs)
        except (ValueError, RuntimeError) as exc:  # planners.NoPath is a RuntimeError
            out.update(success=False, steps=0, wall_hits=0, frames=1, lost=0, reason=str(exc))
            return out
        out["plan"] = follower.paths[0]
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(follower.act(obs))
            done = terminated or truncated
            v = info["vision"]
            truth = board.ball_position()
            out["pos_err"].append(float(np.linalg.norm(obs["achieved_goal"] - truth)))
            out["vel_err"].append(float(np.linalg.norm(v["velocity"] - board.ball_velocity())))
            if record:
                out["true"].append(truth.copy())
                out["seen"].append(np.asarray(obs["achieved_goal"], float))
        out.update(success=bool(info["is_success"]), steps=int(info["steps"]),
                   wall_hits=int(info["collisions"]), frames=int(info["vision"]["frames"]),
                   lost=int(info["vision"]["lost"]), reason=None)
        return out
    finally:
        env.close()


def run_true(maze, options: dict, seed: int = 0, max_steps: int = 3000, low=None) -> dict:
    """The same agent on the true state and the true map (the baseline of the closed loop)."""
    import gymnasium as gym

    import maze as _maze  # noqa: F401
    from controllers import PlanFollower, make_controller

    env = gym.make("Labyrinth-v0", maze=maze, max_episode_steps=max_steps)
    try:
        low = low if low is not None else make_controller("mpc", env=env)
        follower = PlanFollower(maze=maze, planner="convex", low=low)
        obs, info = env.reset(seed=seed, options=options)
        follower.reset(obs)
        done, info = False, None
        while not done:
            obs, _, terminated, truncated, info = env.step(follower.act(obs, info))
            done = terminated or truncated
        return {"success": bool(info["is_success"]), "steps": int(info["steps"]),
                "wall_hits": int(info["collisions"])}
    finally:
        env.close()


def perception_speed(maze, pose: dict, frames: int = 300) -> tuple[float, float]:
    """Frames per second of the whole perception step (markers, ball, filter, prediction) on
    rendered frames of a ball rolling on ``maze`` (one frame per simulation step), and of
    rendering those frames in the simulator."""
    from maze.board import Board
    from maze.camera import PerspectiveCamera
    from vision import BallTracker

    cfg = camera_config(pose, track_camera(maze))
    with Board(maze, camera=cfg) as board:
        board.reset(board.rest_point())
        cam: PerspectiveCamera = board.camera
        tracker = BallTracker(maze.size_m, board.ball.radius, board.wall_height,
                              cam.calibration() if cfg.distortion else None)
        images, tilts = [], []
        t0 = time.perf_counter()
        for i in range(frames):
            board.set_command((0.06 * np.sin(i / 15), 0.06 * np.cos(i / 20)))
            board.step()
            images.append(board.camera_image())
            tilts.append(board.tilt())
        render = frames / (time.perf_counter() - t0)
    gain = 9.81 / (1.0 + board.ball.inertia_factor)
    t0 = time.perf_counter()
    for i, (img, tilt) in enumerate(zip(images, tilts, strict=True)):
        t = i * board.dt  # a frame at every step
        tracker.control(t, gain * np.sin(tilt))
        tracker.update(img, t, tilt)
        tracker.estimate(t + cfg.delay)
    return frames / (time.perf_counter() - t0), render


# ---------------------------------------------------------------------------- pictures
def _metre_axes(ax) -> None:
    import matplotlib.ticker as mticker

    ax.xaxis.set_major_locator(mticker.MultipleLocator(0.05))
    ax.yaxis.set_major_locator(mticker.MultipleLocator(0.05))
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.tick_params(labelsize=7)


def _legend_below(ax, ncol: int = 2) -> None:
    """The axes' legend under its axis labels, where it hides no data."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=ncol, fontsize=7,
              frameon=False)


def figures(out, layout: str = "wooden", loop_layout: str = "wooden_easy", pose: int = 1) -> list:
    """The README's pictures: a camera frame, its map against the true board, and a tracked
    episode against the true path, into folder ``out``. Returns the files written."""
    from pathlib import Path

    import matplotlib.patches as mpatches

    from maze import Maze, render
    from maze.board import Board
    from vision import see_board

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    true = Maze.named(layout)
    cfg = camera_config(POSES[pose], MAP_CAMERA)
    with Board(true, camera=cfg) as board:
        board.reset(board.rest_point(), goal_xy=true.goal_xy)
        image = board.camera_image()
    seen = see_board(image, true.size_m)
    files = []

    fig, ax = render.new_figure(1, size=6.0)
    ax = np.ravel([ax])[0]
    ax.imshow(image)
    uv = seen.view.markers
    ax.scatter(uv[:4, 0], uv[:4, 1], s=60, facecolors="none", edgecolors="k", lw=1.0,
               label="markers on the frame's top (12 mm up)")
    ax.scatter(uv[4:, 0], uv[4:, 1], s=160, marker="s", facecolors="none", edgecolors="k",
               lw=1.0, label="markers at the plate's level")
    ax.set_title(f"camera frame: {layout}, tilted {POSES[pose]['tilt_deg']:g} deg, "
                 f"{cfg.width} x {cfg.height}", fontsize=9)
    ax.set_xlabel("u (px)", fontsize=8)
    ax.set_ylabel("v (px)", fontsize=8)
    ax.tick_params(labelsize=7)
    _legend_below(ax)
    files.append(render.save_figure(fig, out / "frame.png", dpi=90))

    w, h = true.size_m
    fig, axes = render.new_figure(2, size=5.0, ncols=2)
    a0, a1 = np.ravel(axes)[:2]
    a0.imshow(seen.rectified, extent=(-w / 2, w / 2, -h / 2, h / 2))
    a0.set_title("the frame rectified onto the plate", fontsize=9)
    _metre_axes(a0)
    render.draw_layout(a1, seen.maze, title="the map seen (walls, holes, start, goal)",
                       course=False, scale=False)
    for x0, y0, x1, y1 in true.geometry.walls:
        a1.add_patch(mpatches.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="tab:red",
                                        lw=0.6, ls="--", zorder=3))
    for x, y, r in true.geometry.holes:
        a1.add_patch(mpatches.Circle((x, y), r, fill=False, ec="tab:cyan", lw=0.6, zorder=3))
    a1.plot([], [], ls="--", color="tab:red", lw=0.8, label="true walls (outline)")
    a1.plot([], [], "o", mfc="none", mec="tab:cyan", label="true holes (outline)")
    a1.set_xticks(np.arange(-0.1, 0.11, 0.05))
    a1.set_yticks(np.arange(-0.1, 0.11, 0.05))
    _metre_axes(a1)
    _legend_below(a1)
    files.append(render.save_figure(fig, out / "map.png", dpi=90))

    import gymnasium as gym

    import planners
    from controllers import make_controller

    loop_true = Maze.named(loop_layout)
    with Board(loop_true, camera=cfg) as board:
        board.reset(board.rest_point(), goal_xy=loop_true.goal_xy)
        loop_seen = see_board(board.camera_image(), loop_true.size_m).maze
    env = gym.make("Labyrinth-v0", maze=loop_true)
    low = make_controller("mpc", env=env)
    graph = planners.build("convex", loop_true, clearance=low.physics.radius + 0.001, seed=0)
    options = {"start": env.unwrapped.fit_point(loop_true.start_xy),
               "goal": env.unwrapped.fit_point(loop_true.goal_xy)}
    try:
        graph.plan(options["start"], options["goal"])
    except planners.NoPath:
        options = pick_episode(env, graph, np.random.default_rng(0))
    env.close()
    ep = run_from_pixels(loop_true, loop_seen, camera_config(POSES[pose], track_camera(loop_true)),
                         options, seed=0, low=low, record=True)
    tr, sn = np.asarray(ep["true"]), np.asarray(ep["seen"])
    fig, axes = render.new_figure(2, size=5.0, ncols=2)
    a0, a1 = np.ravel(axes)[:2]
    render.draw_layout(a0, loop_seen, start_xy=options["start"], goal_xy=options["goal"],
                       title=f"{loop_layout} from pixels: "
                       f"{'reached the goal' if ep['success'] else 'failed'} in "
                       f"{ep['steps'] / 100:.1f} s", course=False, scale=False)
    if ep["plan"] is not None:
        render.draw_polyline(a0, ep["plan"], color="tab:orange", lw=1.0, ls="--",
                             label="plan on the seen map")
    render.draw_polyline(a0, tr, color="k", lw=2.2, label="true ball path")
    render.draw_polyline(a0, sn, color="tab:cyan", lw=1.0, label="tracked ball (observed)")
    a0.set_xticks(np.arange(-0.1, 0.11, 0.05))
    a0.set_yticks(np.arange(-0.1, 0.11, 0.05))
    _metre_axes(a0)
    _legend_below(a0)
    t = np.arange(1, len(ep["pos_err"]) + 1) / 100
    a1.plot(t, np.asarray(ep["pos_err"]) * 1e3, color="tab:blue", lw=0.8,
            label="position error (mm)")
    a1.plot(t, np.asarray(ep["vel_err"]) * 100, color="tab:orange", lw=0.8,
            label="velocity error (cm/s)")
    a1.set_xlabel("time (s)", fontsize=8)
    a1.set_title(f"observation vs the simulator's state: {ep['frames']} frames, "
                 f"{ep['lost']} lost", fontsize=9)
    a1.tick_params(labelsize=7)
    a1.grid(alpha=0.3)
    _legend_below(a1)
    files.append(render.save_figure(fig, out / "track.png", dpi=90))
    return files


# ---------------------------------------------------------------------------- main
def _layouts(args) -> list[tuple[str, object]]:
    """``(family, maze)`` of the benchmark's boards."""
    from maze import Maze, suite

    if args.layouts:
        return [("layouts", suite.layout(n) if "/" in n else Maze.named(n))
                for n in args.layouts.split(",")]
    fams = args.families.split(",") if args.families else [
        f for f in ("boards", "hard") if f in suite.families()]
    unknown = [f for f in fams if f not in suite.families()]
    if unknown:
        raise SystemExit(f"unknown suite families {unknown}; known: {suite.families()}")
    return [(f, m) for f in fams for m in suite.layouts(f, quick=args.quick)]


def main(argv: list[str] | None = None) -> int:
    from experiments.evaluation import load
    from maze import Maze

    parser = argparse.ArgumentParser(prog="python -m experiments.bench vision")
    parser.add_argument("--layouts", default=None,
                        help="comma-separated layouts (built-in names or suite names)")
    parser.add_argument("--families", default=None,
                        help="suite families (default: boards, and hard where it exists)")
    parser.add_argument("--poses", type=int, default=3, help="camera poses per layout (1-5)")
    parser.add_argument("--pairs", type=int, default=PAIRS, help="plan pairs per map")
    parser.add_argument("--quick", action="store_true", help="the suite's quick subset, 1 pose")
    parser.add_argument("--holes", action="store_true", help="print every hole's errors")
    parser.add_argument("--closed-loop", action="store_true",
                        help="also the tracking and closed-loop figures (slow)")
    parser.add_argument("--max-steps", type=int, default=3000, help="episode limit, steps")
    parser.add_argument("--pictures", "--figures", dest="pictures", metavar="DIR", default=None,
                        help="only draw the docs' pictures into DIR (e.g. docs/vision)")
    args = parser.parse_args(argv)
    if args.pictures:
        for path in figures(args.pictures):
            print(path)
        return 0
    logging.getLogger("vision").setLevel(logging.ERROR)
    layouts = _layouts(args)
    n_poses = 1 if args.quick else max(1, min(args.poses, len(POSES)))
    cpu0 = time.process_time()
    rng = np.random.default_rng(0)
    maps: list[MapResult] = []
    seen_maps = {}
    print(f"vision benchmark ({load()}): {len(layouts)} boards x {n_poses} camera poses; map "
          f"camera {MAP_CAMERA['width']}x{MAP_CAMERA['height']}, {MAP_CAMERA['supersample']}x"
          f"{MAP_CAMERA['supersample']} rays/px, blur {MAP_CAMERA['blur']} px, read noise "
          f"{MAP_CAMERA['noise']}, photon noise {MAP_CAMERA['shot_noise']} x level")
    print()
    print(f"map from one frame: wall-edge error (mean, worst, where), holes (worst centre and "
          f"|radius| error), plans on the seen map (+{EXTRA * 1e3:g} mm) valid on the truth; "
          "mm, CPU s")
    head = (f"{'board':<26} {'pose':>4} {'edge':>6} {'worst':>6} {'at (x, y)':>16} "
            f"{'holes':>7} {'centre':>6} {'radius':>6} {'valid':>7} {'invalid':>7} "
            f"{'no path':>7} {'cpu_s':>5}")
    print(head)
    print("-" * len(head))
    for family, m in layouts:
        for k in range(n_poses):
            res, seen = measure_map(m, family, k, POSES[k], rng, args.pairs)
            maps.append(res)
            seen_maps[(m.name, k)] = seen
            if res.error:
                print(f"{m.name:<26} {k:>4}  FAILED: {res.error}")
                continue
            h, v = res.holes, res.validity
            found = int(np.isfinite(h.centre).sum())
            cen = np.max(h.centre[np.isfinite(h.centre)], initial=0.0) * 1e3
            rad = np.nanmax(np.abs(h.radius), initial=0.0) * 1e3 if found else 0.0
            where = f"({res.edge_where[0] * 1e3:.1f}, {res.edge_where[1] * 1e3:.1f})"
            print(f"{m.name:<26} {k:>4} {res.edge_mean * 1e3:6.3f} {res.edge_worst * 1e3:6.3f} "
                  f"{where:>16} {found:>3}/{len(h.true):<3} {cen:6.3f} {rad:6.3f} "
                  f"{v.valid:>3}/{v.pairs:<3} {v.invalid:>7} {v.no_path:>7} "
                  f"{res.map_cpu_s:5.2f}")
            if args.holes and len(h.true):
                for (x, y, r), c, dr in zip(h.true, h.centre, h.radius, strict=True):
                    print(f"    hole ({x * 1e3:7.2f}, {y * 1e3:7.2f}) r {r * 1e3:4.2f}: centre "
                          f"{c * 1e3:.3f}, radius {dr * 1e3:+.3f}")

    print()
    print("env.render() default picture (256 x 256, straight down): frame corners' least "
          "distance to the picture's edge, markers found, map accepted, wall-edge error (mm)")
    renders = render_check()
    for r in renders:
        got = (f"accepted, all 8 markers in one projection: {r.get('full')}, edge mean "
               f"{r['edge_mean'] * 1e3:.3f} worst {r['edge_worst'] * 1e3:.3f}"
               if r["accepted"] else f"REFUSED: {r.get('error')}")
        print(f"  {r['layout']:<22} {r['size_m'][0]:.3f} x {r['size_m'][1]:.3f} m: corners "
              f"{r['corner_px']:.1f} px inside, {r['markers']}/8 markers, {got}")

    episodes = []
    if args.closed_loop:
        episodes = closed_loop([m for _, m in layouts], seen_maps, n_poses, args.max_steps)
    fps, render_fps = perception_speed(Maze.named("classic"), POSES[0])
    print()
    from experiments.evaluation import report

    met = report(summarize(maps, renders, episodes, fps, render_fps))
    print(f"CPU {time.process_time() - cpu0:.0f} s ({load()})")
    return 0 if met == len(summarize(maps, renders, episodes, fps, render_fps)) else 1


def closed_loop(layouts, seen_maps: dict, n_poses: int, max_steps: int) -> list[dict]:
    """Tracking and the closed loop from pixels on each layout and pose (a table)."""
    import gymnasium as gym

    import planners
    from controllers import make_controller

    print()
    print("tracking and closed loop (mpc + convex; pixels: seen map and tracked ball; "
          "errors at every step, mm and cm/s)")
    head = (f"{'layout':<26} {'pose':>4} {'true':>5} {'pixels':>6} {'pos med':>7} "
            f"{'pos p99':>7} {'vel med':>7} {'frames':>6} {'lost':>4}")
    print(head)
    print("-" * len(head))
    low, episodes = None, []
    for m in layouts:
        env = gym.make("Labyrinth-v0", maze=m, max_episode_steps=max_steps)
        if low is None:
            low = make_controller("mpc", env=env)
        graph = planners.build("convex", m, clearance=m.clearances(low.physics.radius)[0],
                               seed=0)
        for k in range(n_poses):
            seen = seen_maps.get((m.name, k))
            if seen is None:
                continue
            opts = pick_episode(env, graph, np.random.default_rng(1000 * k + len(m.name)))
            true = run_true(m, opts, seed=k, max_steps=max_steps, low=low)
            pix = run_from_pixels(m, seen, camera_config(POSES[k], track_camera(m)), opts,
                                  seed=k, max_steps=max_steps, low=low)
            pe, ve = np.array(pix["pos_err"]) * 1e3, np.array(pix["vel_err"]) * 100
            episodes.append({"layout": m.name, "pose": k, "true": true["success"],
                             "pixels": pix["success"], "pos": pe, "vel": ve,
                             "frames": pix["frames"], "lost": pix["lost"]})
            med = f"{np.median(pe):7.2f} {np.percentile(pe, 99):7.2f} {np.median(ve):7.2f}" \
                if len(pe) else f"{'-':>7} {'-':>7} {'-':>7}"
            print(f"{m.name:<26} {k:>4} {str(true['success']):>5} {str(pix['success']):>6} "
                  f"{med} {pix['frames']:6d} {pix['lost']:4d}")
        env.close()
    return episodes


def summarize(maps: list[MapResult], renders: list[dict], episodes: list[dict], fps: float,
              render_fps: float) -> list:
    """The targets (:class:`experiments.evaluation.Target`)."""
    from experiments.evaluation import Target

    t = TARGETS
    ok_maps = [r for r in maps if r.error is None]
    failed = [f"{r.layout}/{r.pose}" for r in maps if r.error is not None]
    out = [Target("every frame mapped", not failed, f"{len(ok_maps)}/{len(maps)}" + (
        f" (failed: {', '.join(failed)})" if failed else ""))]
    if ok_maps:
        worst = max(ok_maps, key=lambda r: r.edge_worst)
        fams = sorted({r.family for r in ok_maps})
        per = ", ".join(f"{f} {max(r.edge_worst for r in ok_maps if r.family == f) * 1e3:.3f}"
                        for f in fams)
        out.append(Target(f"worst wall-edge error <= {t['edge_worst_mm']:g} mm on every map",
                          worst.edge_worst * 1e3 <= t["edge_worst_mm"],
                          f"worst {worst.edge_worst * 1e3:.3f} mm ({worst.layout}/{worst.pose} "
                          f"at {worst.edge_where[0] * 1e3:.1f}, {worst.edge_where[1] * 1e3:.1f}"
                          f" mm); per family {per}; mean over maps "
                          f"{np.mean([r.edge_mean for r in ok_maps]) * 1e3:.3f} mm"))
        cen = np.concatenate([r.holes.centre for r in ok_maps])
        rad = np.concatenate([r.holes.radius for r in ok_maps])
        hit = np.isfinite(cen)
        ok = hit.all() and (cen <= t["centre_mm"] * 1e-3).all() and (
            np.abs(rad) <= t["radius_mm"] * 1e-3).all()
        out.append(Target(f"every hole found (centre <= {t['centre_mm']:g} mm, |radius| <= "
                          f"{t['radius_mm']:g} mm)", bool(ok),
                          f"{int(hit.sum())}/{len(cen)}; centre median "
                          f"{np.median(cen[hit]) * 1e3:.3f}, p95 "
                          f"{np.percentile(cen[hit], 95) * 1e3:.3f}, worst "
                          f"{cen[hit].max() * 1e3:.3f} mm; radius median "
                          f"{np.median(rad[hit]) * 1e3:+.3f}, worst |error| "
                          f"{np.abs(rad[hit]).max() * 1e3:.3f} mm"))
        ph = sum(r.holes.phantoms for r in ok_maps)
        out.append(Target("no phantom holes", ph == 0, f"{ph}"))
        for fam in fams:
            vs = [r.validity for r in ok_maps if r.family == fam]
            pairs = sum(v.pairs for v in vs)
            valid = sum(v.valid for v in vs)
            share = valid / pairs if pairs else float("nan")
            worst_map = min((r for r in ok_maps if r.family == fam),
                            key=lambda r: r.validity.share)
            out.append(Target(
                f"{fam}: plans on the seen map (+{EXTRA * 1e3:g} mm) valid on the truth >= "
                f"{t['valid_share']:.0%} of pairs", pairs > 0 and share >= t["valid_share"],
                f"{valid}/{pairs} = {share:.1%} (invalid {sum(v.invalid for v in vs)}, no path "
                f"{sum(v.no_path for v in vs)}; {sum(v.through_passages for v in vs)} pairs "
                f"across narrow passages); worst map {worst_map.layout}/{worst_map.pose} "
                f"{worst_map.validity.share:.0%}"))
    bad = [r["layout"] for r in renders if not r["accepted"] or not r["corner_px"] > 0
           or r["markers"] < 8]
    out.append(Target("env.render()'s default picture frames the board with all 8 markers "
                      "and is mapped", not bad,
                      f"{len(renders) - len(bad)}/{len(renders)}" + (
                          f" (not: {', '.join(bad)})" if bad else "") + "; least corner "
                      f"margin {min(r['corner_px'] for r in renders):.1f} px"))
    if episodes:
        pe = np.concatenate([e["pos"] for e in episodes])
        ve = np.concatenate([e["vel"] for e in episodes])
        out.append(Target(f"tracking median position error <= {t['pos_median_mm']:g} mm",
                          float(np.median(pe)) <= t["pos_median_mm"], f"{np.median(pe):.2f} mm"))
        out.append(Target(f"tracking p99 position error <= {t['pos_p99_mm']:g} mm",
                          float(np.percentile(pe, 99)) <= t["pos_p99_mm"],
                          f"{np.percentile(pe, 99):.2f} mm (max {pe.max():.2f})"))
        out.append(Target(f"tracking median velocity error <= {t['vel_median_cms']:g} cm/s",
                          float(np.median(ve)) <= t["vel_median_cms"],
                          f"{np.median(ve):.2f} cm/s (p90 {np.percentile(ve, 90):.2f})"))
        lost = sum(e["lost"] for e in episodes)
        frames = sum(e["frames"] for e in episodes)
        out.append(Target("no lost frames in normal light", lost == 0, f"{lost} of {frames}"))
        s_true = float(np.mean([e["true"] for e in episodes]))
        s_pix = float(np.mean([e["pixels"] for e in episodes]))
        ratio = s_pix / s_true if s_true > 0 else float("nan")
        out.append(Target(f"closed loop from pixels >= {t['success_ratio']:.0%} of the true "
                          "state's success", s_true > 0 and ratio >= t["success_ratio"],
                          f"{s_pix:.0%} vs {s_true:.0%} on {len(episodes)} episodes "
                          f"(ratio {ratio:.2f})"))
    out.append(Target(f"perception keeps up with the camera (>= {t['fps']:g} frames/s)",
                      fps >= t["fps"], f"{fps:.0f} frames/s = {fps / 60:.1f} x the camera's "
                      f"60 Hz = {fps / render_fps:.1f} x the simulator's render of the same "
                      f"frames ({render_fps:.0f} frames/s)"))
    return out


if __name__ == "__main__":
    raise SystemExit(main())
