"""Benchmark of seeing the board: ``python -m experiments.bench vision [--quick] [--layouts a,b]
[--poses N] [--no-closed-loop]``.

On every built-in layout and wooden board (``Maze.names()``), each seen by the camera from
``N`` poses (default 5: tilts of 4-12 degrees from several sides, offsets, rolls, one lens with
distortion that the map undoes with the camera's calibration):

- **map** (one 1280 x 960 frame, 2 x 2 rays per pixel): wall IoU against the true layout (exact
  areas of the two rectangle unions), every hole found (centre within 1 mm, radius within
  0.5 mm; a grid's square holes: centre within 1 mm, half sides within 0.5 mm), no phantom
  holes, and the convex planner's plans on the seen map valid on the true one (every segment
  clear of the true walls by the ball's radius and its centre off every true hole);
- **tracking** (320 x 240 frames at 60 Hz, one frame late, through
  :class:`maze.vision.CameraObservation`): the error of the observed ball position and velocity
  at every step against the simulator's, median and 99th percentile, and lost frames;
- **closed loop**: ``PlanFollower(maze=seen_map, planner="convex", low=mpc)`` on the wrapped env
  against the same agent on the true state and the true map, on the same episodes;
- **speed**: frames per second of the whole perception step (markers, ball, filter) against the
  camera's 60 Hz and against rendering the same frame in the simulator.

Every figure is printed next to its target with PASS or MISS; the exit status is 0 when all pass.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from dataclasses import dataclass

import numpy as np

MAP_CAMERA = {"width": 1280, "height": 960, "supersample": 2}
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
TARGETS = {"iou": 0.97, "centre_mm": 1.0, "radius_mm": 0.5, "pos_median_mm": 1.0,
           "pos_p99_mm": 3.0, "vel_median_cms": 2.0, "success_ratio": 0.9, "fps": 60.0}
PAIRS = 20  # random start-goal pairs planned per seen map


@dataclass
class MapResult:
    """Figures of one map: layout, pose, IoU, hole errors, plan validity, times."""

    layout: str
    pose: int
    iou: float = float("nan")
    holes: int = 0
    found: int = 0
    centre_mm: float = 0.0
    size_mm: float = 0.0
    phantoms: int = 0
    pairs: int = 0
    plans: int = 0
    valid: int = 0
    faults: int = 0
    map_s: float = 0.0
    render_s: float = 0.0
    error: str | None = None


def union_area(boxes: np.ndarray):
    """The union of axis-aligned boxes ``(K, 4)`` as one shapely geometry."""
    import shapely

    boxes = np.asarray(boxes, float).reshape(-1, 4)
    if not len(boxes):
        return shapely.Polygon()
    return shapely.union_all(shapely.box(*boxes.T))


def wall_iou(true_walls: np.ndarray, seen_walls: np.ndarray) -> float:
    """Intersection over union of two sets of wall rectangles (exact areas)."""
    a, b = union_area(true_walls), union_area(seen_walls)
    union = a.union(b).area
    return float(a.intersection(b).area / union) if union > 0 else 1.0


def match_holes(true: np.ndarray, seen: np.ndarray, centre_tol: float, size_tol: float,
                columns: int) -> tuple[int, float, float, int]:
    """Match true holes to seen ones (nearest centre).

    Args:
        true: ``(N, 3)`` discs or ``(N, 4)`` boxes, metres.
        seen: the same kind, seen.
        centre_tol: largest centre error of a found hole, m.
        size_tol: largest radius (half side) error of a found hole, m.
        columns: 3 for discs, 4 for boxes.

    Returns:
        holes found within both tolerances, the worst centre error and the worst size error
        over the matched holes (metres), and the seen holes matched to no true one within
        3 mm (phantoms).
    """
    true = np.asarray(true, float).reshape(-1, columns)
    seen = np.asarray(seen, float).reshape(-1, columns)

    def centre(h):
        return h[:, :2] if columns == 3 else (h[:, :2] + h[:, 2:]) / 2

    def size(h):
        return h[:, 2:3] if columns == 3 else (h[:, 2:] - h[:, :2]) / 2

    if not len(true) or not len(seen):
        return 0, 0.0, 0.0, len(seen)
    d = np.linalg.norm(centre(true)[:, None] - centre(seen)[None], axis=2)
    j = d.argmin(axis=1)
    dc = d[np.arange(len(true)), j]
    ds = np.abs(size(true) - size(seen)[j]).max(axis=1)
    found = int(((dc <= centre_tol) & (ds <= size_tol)).sum())
    phantoms = int((d.min(axis=0) > 0.003).sum())
    return found, float(dc.max()), float(ds.max()), phantoms


def plan_validity(true_maze, seen_maze, radius: float, rng: np.random.Generator,
                  pairs: int = PAIRS) -> tuple[int, int, int, int]:
    """Plans of the convex planner on the seen map between random pairs of points for which
    the same planner on the true map gives a valid plan, and how many of the seen map's plans
    are valid on the true board (every segment clear of its walls by ``radius``, the centre
    off its holes).

    Returns:
        ``(pairs, planned, valid, planner_faults)``: pairs asked, plans the seen map gave for
        them, the valid ones; and pairs left out because the true map's own plan was invalid
        (the planner's fault, not the map's).
    """
    import planners

    clearance, hole_clearance = radius + 0.001, 0.001
    seen_graph = planners.build("convex", seen_maze, clearance=clearance, seed=0)
    true_graph = planners.build("convex", true_maze, clearance=clearance, seed=0)
    g_true, g_seen = true_maze.geometry, seen_maze.geometry

    def ok(path) -> bool:
        return bool(g_true.segment_clear(path[:-1], path[1:], radius, 0.0).all())

    regions = g_true.regions(clearance, hole_clearance)
    weights = np.array([r.area for r in regions])
    tried = planned = valid = faults = 0
    for _ in range(8 * pairs):
        if tried == pairs:
            break
        region = regions[int(rng.choice(len(regions), p=weights / weights.sum()))]
        a, b = g_true.sample_in(rng, region, clearance, hole_clearance, n=2)
        if not g_seen.fits(np.stack([a, b]), clearance, hole_clearance).all():
            continue  # the seen map has a wall or hole there: no plan is asked for
        try:
            if not ok(true_graph.plan(a, b)):
                faults += 1
                continue
        except planners.NoPath:
            continue  # the planner does not join them on the true map either
        tried += 1
        try:
            path = seen_graph.plan(a, b)
        except planners.NoPath:
            continue
        planned += 1
        valid += ok(path)
    return tried, planned, valid, faults


def camera_config(pose: dict, base: dict, **extra):
    from maze.camera import CameraConfig

    return CameraConfig(**{**base, **pose, **extra})


def measure_map(maze, k: int, pose: dict, rng: np.random.Generator):
    """One map of ``maze`` from pose ``k``: its figures and the seen maze (or None)."""
    from maze.board import Board
    from vision import see_board

    res = MapResult(maze.name, k)
    cfg = camera_config(pose, MAP_CAMERA)
    with Board(maze, camera=cfg) as board:
        board.reset(board.rest_point(), goal_xy=maze.goal_xy)
        t0 = time.perf_counter()
        image = board.camera_image()
        res.render_s = time.perf_counter() - t0
        calibration = board.camera.calibration() if cfg.distortion else None
        radius = board.ball.radius
    t0 = time.perf_counter()
    try:
        seen = see_board(image, maze.size_m, calibration=calibration).maze
    except ValueError as exc:
        res.error = str(exc)
        return res, None
    res.map_s = time.perf_counter() - t0
    g, s = maze.geometry, seen.geometry
    res.iou = wall_iou(g.walls, s.walls)
    res.holes = len(g.holes) + len(g.pits)
    found, dc, ds, ph = match_holes(g.holes, s.holes, 1e-3, 5e-4, 3)
    found2, dc2, ds2, ph2 = match_holes(g.pits, s.pits, 1e-3, 5e-4, 4)
    res.found, res.phantoms = found + found2, ph + ph2
    res.centre_mm, res.size_mm = 1e3 * max(dc, dc2), 1e3 * max(ds, ds2)
    res.pairs, res.plans, res.valid, res.faults = plan_validity(maze, seen, radius, rng)
    return res, seen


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
    low=mpc)``) and acts on the tracked ball (:class:`maze.vision.CameraObservation`); the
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
        except ValueError as exc:  # planners.NoPath is a ValueError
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
def main(argv: list[str] | None = None) -> int:
    from maze import Maze

    parser = argparse.ArgumentParser(prog="python -m experiments.bench vision")
    parser.add_argument("--layouts", default=None,
                        help="comma-separated layouts (default: every Maze.names())")
    parser.add_argument("--poses", type=int, default=len(POSES), help="camera poses per layout")
    parser.add_argument("--quick", action="store_true",
                        help="classic, holes and wooden_easy from 2 poses")
    parser.add_argument("--no-closed-loop", action="store_true", help="skip the closed loop")
    parser.add_argument("--max-steps", type=int, default=3000, help="episode limit, steps")
    parser.add_argument("--figures", metavar="DIR", default=None,
                        help="only draw the README's pictures into DIR (e.g. docs/vision)")
    args = parser.parse_args(argv)
    if args.figures:
        for path in figures(args.figures):
            print(path)
        return 0
    logging.getLogger("vision").setLevel(logging.ERROR)
    names = (args.layouts.split(",") if args.layouts else
             ["classic", "holes", "wooden_easy"] if args.quick else Maze.names())
    n_poses = 2 if args.quick and args.poses == len(POSES) else max(1, min(args.poses, len(POSES)))
    unknown = [n for n in names if n not in Maze.names()]
    if unknown:
        parser.error(f"unknown layout(s) {unknown}; known: {', '.join(Maze.names())}")
    t_start = time.perf_counter()
    rng = np.random.default_rng(0)
    maps: list[MapResult] = []
    seen_maps = {}
    print(f"vision benchmark: {len(names)} layouts x {n_poses} camera poses; map camera "
          f"{MAP_CAMERA['width']}x{MAP_CAMERA['height']} ({MAP_CAMERA['supersample']}x"
          f"{MAP_CAMERA['supersample']} rays/px), tracking camera {TRACK_CAMERA['width']}x"
          f"{TRACK_CAMERA['height']} (twice that for boards over {TRACK_SPAN:g} m) at 60 Hz, one "
          "frame late")
    print()
    head = (f"{'layout':<12} {'pose':>4} {'wall IoU':>8} {'holes':>9} {'centre':>7} "
            f"{'size':>6} {'phantom':>7} {'planned':>8} {'valid':>6} {'map_s':>6} {'render_s':>8}")
    print("map from one image (centre, size: worst error over the holes, mm)")
    print(head)
    print("-" * len(head))
    for name in names:
        m = Maze.named(name)
        for k in range(n_poses):
            res, seen = measure_map(m, k, POSES[k], rng)
            maps.append(res)
            seen_maps[(name, k)] = seen
            if res.error:
                print(f"{name:<12} {k:>4}  FAILED: {res.error}")
                continue
            print(f"{name:<12} {k:>4} {res.iou:8.4f} {res.found:>4}/{res.holes:<4} "
                  f"{res.centre_mm:7.2f} {res.size_mm:6.2f} {res.phantoms:7d} "
                  f"{res.plans:>3}/{res.pairs:<4} {res.valid:>6} {res.map_s:6.2f} "
                  f"{res.render_s:8.2f}")

    episodes = []
    if not args.no_closed_loop:
        import gymnasium as gym

        import planners
        from controllers import make_controller

        print()
        print("tracking and closed loop (mpc + convex; pixels: seen map and tracked ball; "
              "errors at every step, mm and cm/s)")
        head = (f"{'layout':<12} {'pose':>4} {'true':>5} {'pixels':>6} {'pos med':>7} "
                f"{'pos p99':>7} {'vel med':>7} {'frames':>6} {'lost':>4} {'wall_s':>6}")
        print(head)
        print("-" * len(head))
        low = None
        for name in names:
            m = Maze.named(name)
            env = gym.make("Labyrinth-v0", maze=m, max_episode_steps=args.max_steps)
            if low is None:
                low = make_controller("mpc", env=env)
            graph = planners.build("convex", m, clearance=low.physics.radius + 0.001, seed=0)
            for k in range(n_poses):
                seen = seen_maps.get((name, k))
                if seen is None:
                    continue
                opts = pick_episode(env, graph, np.random.default_rng(1000 * k + len(name)))
                true = run_true(m, opts, seed=k, max_steps=args.max_steps, low=low)
                t0 = time.perf_counter()
                pix = run_from_pixels(m, seen, camera_config(POSES[k], track_camera(m)), opts,
                                      seed=k, max_steps=args.max_steps, low=low)
                wall = time.perf_counter() - t0
                pe, ve = np.array(pix["pos_err"]) * 1e3, np.array(pix["vel_err"]) * 100
                episodes.append({"layout": name, "pose": k, "true": true["success"],
                                 "pixels": pix["success"], "pos": pe, "vel": ve,
                                 "frames": pix["frames"], "lost": pix["lost"]})
                med = f"{np.median(pe):7.2f} {np.percentile(pe, 99):7.2f} {np.median(ve):7.2f}" \
                    if len(pe) else f"{'-':>7} {'-':>7} {'-':>7}"
                print(f"{name:<12} {k:>4} {str(true['success']):>5} {str(pix['success']):>6} "
                      f"{med} {pix['frames']:6d} {pix['lost']:4d} {wall:6.1f}")
            env.close()

    fps, render_fps = perception_speed(Maze.named("classic"), POSES[0])
    print()
    checks = summarize(maps, episodes, fps, render_fps)
    for label, ok, detail in checks:
        print(f"{'PASS' if ok else 'MISS'}  {label}: {detail}")
    print(f"total {time.perf_counter() - t_start:.0f} s")
    return 0 if all(ok for _, ok, _ in checks) else 1


def summarize(maps: list[MapResult], episodes: list[dict], fps: float, render_fps: float
              ) -> list[tuple[str, bool, str]]:
    """The targets, each as ``(label, passed, figures)``."""
    t = TARGETS
    ok_maps = [r for r in maps if r.error is None]
    failed = [f"{r.layout}/{r.pose}" for r in maps if r.error is not None]
    checks = [("every frame mapped", not failed,
               f"{len(ok_maps)}/{len(maps)}" + (f" (failed: {', '.join(failed)})" if failed
                                                else ""))]
    if ok_maps:
        worst = min(ok_maps, key=lambda r: r.iou)
        checks.append((f"wall IoU >= {t['iou']:g} on every map", worst.iou >= t["iou"],
                       f"worst {worst.iou:.4f} ({worst.layout}/{worst.pose}), median "
                       f"{np.median([r.iou for r in ok_maps]):.4f}"))
        holes = sum(r.holes for r in ok_maps)
        found = sum(r.found for r in ok_maps)
        with_holes = [r for r in ok_maps if r.holes]
        cen = max((r.centre_mm for r in with_holes), default=0.0)
        size = max((r.size_mm for r in with_holes), default=0.0)
        checks.append((f"every hole found (centre <= {t['centre_mm']:g} mm, radius <= "
                       f"{t['radius_mm']:g} mm)", found == holes,
                       f"{found}/{holes}; worst centre {cen:.2f} mm, worst radius/half side "
                       f"{size:.2f} mm"))
        ph = sum(r.phantoms for r in ok_maps)
        checks.append(("no phantom holes", ph == 0, f"{ph}"))
        pairs = sum(r.pairs for r in ok_maps)
        plans = sum(r.plans for r in ok_maps)
        valid = sum(r.valid for r in ok_maps)
        checks.append(("plans on the seen map valid on the true one", plans > 0 and valid == plans,
                       f"{valid}/{plans} plans valid; the seen map planned {plans} of the "
                       f"{pairs} pairs the true map's planner joins validly (left out: "
                       f"{sum(r.faults for r in ok_maps)} pairs whose true-map plan was "
                       "itself invalid)"))
    if episodes:
        pe = np.concatenate([e["pos"] for e in episodes])
        ve = np.concatenate([e["vel"] for e in episodes])
        checks.append((f"tracking median position error <= {t['pos_median_mm']:g} mm",
                       float(np.median(pe)) <= t["pos_median_mm"], f"{np.median(pe):.2f} mm"))
        checks.append((f"tracking p99 position error <= {t['pos_p99_mm']:g} mm",
                       float(np.percentile(pe, 99)) <= t["pos_p99_mm"],
                       f"{np.percentile(pe, 99):.2f} mm (max {pe.max():.2f})"))
        checks.append((f"tracking median velocity error <= {t['vel_median_cms']:g} cm/s",
                       float(np.median(ve)) <= t["vel_median_cms"],
                       f"{np.median(ve):.2f} cm/s (p90 {np.percentile(ve, 90):.2f})"))
        lost = sum(e["lost"] for e in episodes)
        frames = sum(e["frames"] for e in episodes)
        checks.append(("no lost frames in normal light", lost == 0, f"{lost} of {frames}"))
        s_true = float(np.mean([e["true"] for e in episodes]))
        s_pix = float(np.mean([e["pixels"] for e in episodes]))
        ratio = s_pix / s_true if s_true > 0 else float("nan")
        checks.append((f"closed loop from pixels >= {t['success_ratio']:.0%} of the true "
                       "state's success", s_true > 0 and ratio >= t["success_ratio"],
                       f"{s_pix:.0%} vs {s_true:.0%} on {len(episodes)} episodes "
                       f"(ratio {ratio:.2f})"))
    checks.append((f"perception keeps up with the camera (>= {t['fps']:g} frames/s)",
                   fps >= t["fps"], f"{fps:.0f} frames/s = {fps / 60:.1f} x the camera's 60 Hz "
                   f"= {fps / render_fps:.1f} x the simulator's render of the same frames "
                   f"({render_fps:.0f} frames/s)"))
    return checks


if __name__ == "__main__":
    raise SystemExit(main())
