"""Measured counterparts of the reference's chapter-4 figures, into one folder.

``python -m experiments.figures [--out outputs/figures] [--layouts classic ...] [--tb RUN_DIR]``
writes, for the first layout (the reference's figures) and all layouts (its appendix figures):

- 4.1 curiosity graph (fixations of the fovea); 4.2 / 4.15 convex regions and gateway graph;
  4.3 / 4.16 the blurred map; 4.4 / 4.17 attraction points on it; 4.5 / 4.18 the attraction
  graph; 4.6 / 4.19 geometric centres (green) against attraction points (cyan); 4.7 the region
  growers (rows: convex, flood fill, line of sight); and every registered planner's graph;
- 4.9 the dynamics samples of :mod:`controllers.dynamics` and the k-means clusters of
  :mod:`controllers.knn`: (a) ball paths under random commands, (b) the induced accelerations,
  (c) cluster accelerations, (d) cluster commands;
- 4.8 / 4.10 / 4.11 trajectories of the direction, knn and pid controllers (and mpc, and ddpg when
  its checkpoint exists) behind the convex planner, from :func:`experiments.runner.run`;
- 4.12-4.14 training curves of a ``python -m experiments.train`` run given with ``--tb``
  (:func:`experiments.tensorboard.plot`, as ``experiments.report_training`` draws them),
  else a note;

and ``index.md`` with one line per figure.
"""

from __future__ import annotations

import argparse
import logging
import shutil
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TRAJECTORY_FIGURES = {"direction": "4_08", "knn": "4_10", "pid": "4_11", "mpc": "mpc",
                      "ddpg": "ddpg"}


class FigureSet:
    """Collects written figures and their captions for ``index.md``."""

    def __init__(self, out: Path, dpi: int) -> None:
        self.out, self.dpi = out, dpi
        self.entries: list[tuple[str, str]] = []
        out.mkdir(parents=True, exist_ok=True)

    def save(self, fig, name: str, caption: str) -> Path:
        import matplotlib.pyplot as plt

        path = self.out / f"{name}.png"
        fig.savefig(path, dpi=self.dpi)
        plt.close(fig)
        self.add(path, caption)
        return path

    def add(self, path: Path, caption: str) -> None:
        self.entries.append((path.name, caption))
        log.info("wrote %s", path)

    def note(self, text: str) -> None:
        self.entries.append(("", text))
        log.info("%s", text)

    def write_index(self) -> Path:
        lines = ["# Figures of the reference, measured", ""]
        for name, caption in self.entries:
            lines.append(f"- `{name}`: {caption}" if name else f"- {caption}")
        path = self.out / "index.md"
        path.write_text("\n".join(lines) + "\n")
        return path


def _planner_params(name: str) -> dict:
    """Parameters of ``configs/planner/<name>.yaml`` (without ``name``)."""
    from omegaconf import OmegaConf

    file = CONFIGS / "planner" / f"{name}.yaml"
    params = dict(OmegaConf.to_container(OmegaConf.load(file))) if file.is_file() else {}
    params.pop("name", None)
    for key in ("clearance", "hole_clearance"):  # (null in the configs: the pictures set them)
        if params.get(key) is None:
            params.pop(key, None)
    return params


# Planners that grow regions or flood foveae in Python: for pictures of a layout whose raster
# is finer than this many pixels they are drawn on a coarser one (its pixel in the title).
SLOW_PLANNERS = ("curiosity", "floodfill", "los")
PICTURE_PIXELS = 150_000


def clearance_for(maze) -> float:
    """The wall clearance a layout is pictured with: the one a run plans with
    (:meth:`maze.Maze.clearances` for the steel ball)."""
    from controllers.base import Physics

    return maze.clearances(Physics.default("steel").radius)[0]


def _build(name: str, maze, seed: int = 0):
    import planners
    from planners.cspace import resolution

    clearance = clearance_for(maze)
    res = None
    if name in SLOW_PLANNERS:
        fine, _ = resolution(maze.geometry, clearance, planners.DEFAULT_HOLE_CLEARANCE)
        w, h = maze.geometry.size
        if w * h / fine**2 > PICTURE_PIXELS:
            res = float(np.sqrt(w * h / PICTURE_PIXELS))
    return planners.build(name, maze, clearance=clearance, seed=seed, res=res,
                          **_planner_params(name))


def _plan(graph, maze):
    import planners

    if maze.start_xy is None or maze.goal_xy is None:
        return None
    try:
        return graph.plan(maze.start_xy, maze.goal_xy)
    except (planners.NoPath, ValueError):
        return None


def blurred_map(maze, graph, blur: float) -> np.ndarray:
    """The box-blurred floor of algorithm 3 (:func:`planners.regions.blurred_floor`, box side
    ``blur`` metres), for drawing: ``(Hp, Wp)`` float in [0, 1] on the graph's C-space raster."""
    from planners.regions import blurred_floor

    del maze  # the graph's C-space holds the layout
    return blurred_floor(graph.cspace, blur)


def _show_raster(ax, maze, image: np.ndarray, title: str) -> None:
    w, h = maze.size_m
    ax.imshow(image, cmap="gray", extent=(-w / 2, w / 2, -h / 2, h / 2), origin="upper",
              interpolation="nearest")
    ax.set_title(title, fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])


def _panels(mazes: Sequence, draw: Callable, title: str, size: float = 3.2):
    from maze import render

    fig, axes = render.new_figure(len(mazes), size=size, ncols=min(3, len(mazes)))
    for ax, maze in zip(axes, mazes, strict=False):
        draw(ax, maze)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _number(name: str) -> str:
    """``"4_02_convex"`` -> ``"4.2"``."""
    chapter, fig = name.split("_")[:2]
    return f"{int(chapter)}.{int(fig)}"


# ---------------------------------------------------------------------------- planners
def planner_figures(figs: FigureSet, mazes: Sequence, seed: int = 0) -> None:
    """Figures 4.1-4.7 and 4.15-4.19, and one panel per registered planner."""
    import planners
    from maze import render

    first = mazes[0]
    blur = float(_planner_params("attraction").get("blur", 0.03))
    graphs: dict[tuple[str, str], object] = {}

    def graph(name: str, maze):
        key = (name, maze.name)
        if key not in graphs:
            graphs[key] = _build(name, maze, seed)
        return graphs[key]

    def draw_graph(name: str, regions: bool = True):
        def draw(ax, maze):
            g = graph(name, maze)
            render.draw_graph(ax, g, maze, path=_plan(g, maze), show_regions=regions,
                              title=f"{name} on {maze.name}: {len(g.nodes)} nodes",
                              legend=maze is first)
        return draw

    def draw_blur(ax, maze):
        g = graph("attraction", maze)
        _show_raster(ax, maze, blurred_map(maze, g, blur),
                     f"{maze.name}: box blur {blur * 1000:g} mm")

    def draw_attraction_points(ax, maze):
        draw_blur(ax, maze)
        g = graph("attraction", maze)
        kinds = np.asarray(g.kinds)
        render.draw_points(ax, g.nodes[kinds == "attraction"], label="attraction points",
                           **render.NODE_STYLES["attraction"])
        ax.set_title(f"{maze.name}: {int((kinds == 'attraction').sum())} attraction points",
                     fontsize=9)

    def draw_centres_vs_attraction(ax, maze):
        g_c, g_a = graph("convex", maze), graph("attraction", maze)
        render.draw_layout(ax, maze, title=f"{maze.name}: centres vs attraction points")
        render.draw_edges(ax, g_c.nodes, g_c.edges, color="#1b7f3b", lw=0.6, alpha=0.6)
        render.draw_edges(ax, g_a.nodes, g_a.edges, color="#00a5b0", lw=0.6, alpha=0.6)
        render.draw_points(ax, g_c.nodes[np.asarray(g_c.kinds) == "centre"], color="#1b7f3b",
                           size=26, label="geometric centres")
        render.draw_points(ax, g_a.nodes[np.asarray(g_a.kinds) == "attraction"],
                           color="#00d5e0", size=26, label="attraction points")
        if maze is first:
            ax.legend(loc="lower left", fontsize=6, framealpha=0.8)

    specs = [
        ("4_01_curiosity", draw_graph("curiosity", regions=False),
         "fovea flood fill and curiosity-based next point sampling: the curiosity graph"),
        ("4_02_convex", draw_graph("convex"),
         "rectangular convex regions (red) and the gateway graph"),
        ("4_03_blur", draw_blur, "the blurred map from which attraction points are taken"),
        ("4_04_attraction_points", draw_attraction_points, "attraction points by blurring"),
        ("4_05_attraction_graph", draw_graph("attraction"), "graph built on attraction points"),
        ("4_06_centres_vs_attraction", draw_centres_vs_attraction,
         "geometric centres (green) against attraction points (cyan)"),
    ]
    appendix = {"4_02_convex": "4_15", "4_03_blur": "4_16", "4_04_attraction_points": "4_17",
                "4_05_attraction_graph": "4_18", "4_06_centres_vs_attraction": "4_19"}
    for name, draw, caption in specs:
        figs.save(_panels([first], draw, f"figure {_number(name)}", size=4.5),
                  f"fig_{name}", f"{caption} ({first.name})")
        if name in appendix and len(mazes) > 1:
            number = appendix[name]
            figs.save(_panels(mazes, draw, f"figure {_number(number)}"),
                      f"fig_{number}_{name[5:]}", f"{caption}, every layout")

    # 4.7: one row per region grower, one column per layout.
    growers = ("convex", "floodfill", "los")
    fig, axes = render.new_figure(len(growers) * len(mazes), size=2.8, ncols=len(mazes))
    for i, name in enumerate(growers):
        for j, maze in enumerate(mazes):
            g = graph(name, maze)
            render.draw_graph(axes[i * len(mazes) + j], g, maze,
                              title=f"{name} / {maze.name}: {g.stats.get('regions', '?')} regions")
    fig.suptitle("figure 4.7: rows convex, flood fill, line of sight", fontsize=10)
    fig.tight_layout()
    figs.save(fig, "fig_4_07_growers", "region growers: rectangular convexity, flood fill, "
              "line of sight (rows) on every layout (columns)")

    # Every planner of a map; `course` only where the layout carries a course.
    names = [n for n in planners.available() if n != "course" or first.course is not None]
    figs.save(_panels([first] * len(names), _each_planner(names, graph, first),
                      f"every planner on {first.name}"),
              "fig_planners_all", f"the graph of every registered planner on {first.name}")


def _each_planner(names: list[str], graph: Callable, maze) -> Callable:
    from maze import render

    it = iter(names)

    def draw(ax, _maze):
        name = next(it)
        g = graph(name, maze)
        render.draw_graph(ax, g, maze, path=_plan(g, maze), show_regions=False,
                          title=f"{name}: {len(g.nodes)} nodes, "
                                f"{g.stats.get('build_time_s', float('nan')) * 1e3:.0f} ms")
    return draw


# ---------------------------------------------------------------------------- dynamics
def dynamics_figure(figs: FigureSet, n_commands: int = 1500, n_clusters: int = 100,
                    seed: int = 0) -> None:
    """Figure 4.9: random-command samples and their k-means clusters (steel ball)."""
    import matplotlib.pyplot as plt

    from controllers.base import Physics
    from controllers.dynamics import SamplePlan, load_or_collect
    from controllers.knn import ClusterLookup

    samples = load_or_collect(Physics.default("steel"), SamplePlan(n_commands=n_commands))
    quads = samples.quads()
    lookup = ClusterLookup.fit(quads, n_clusters=n_clusters, rng=np.random.default_rng(seed))
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6))
    ax = axes[0]
    for c in range(min(40, len(samples.pos))):
        ax.plot(samples.pos[c, :, 0], samples.pos[c, :, 1], lw=0.7)
        ax.plot(*samples.pos[c, 0], "k.", ms=2)
    ax.set_aspect("equal")
    ax.set_title(f"(a) ball paths, {min(40, len(samples.pos))} of {len(samples.pos)} commands "
                 f"held {samples.pos.shape[1] - 1} steps", fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    deg = np.degrees
    sub = quads[np.random.default_rng(seed).permutation(len(quads))[:6000]]
    ax = axes[1]
    ax.scatter(sub[:, 0], sub[:, 1], c=deg(np.arctan2(sub[:, 3], sub[:, 2])), s=1,
               cmap="hsv", alpha=0.5)
    ax.set_title(f"(b) induced accelerations ({len(quads)} samples;\ncolour: command direction)",
                 fontsize=8)
    ax.set_xlabel("acc x (m/s²)")
    ax.set_ylabel("acc y (m/s²)")
    cen = lookup.centroids
    ax = axes[2]
    ax.scatter(sub[:, 0], sub[:, 1], s=1, color="0.8")
    ax.scatter(cen[:, 0], cen[:, 1], c=np.arange(len(cen)), cmap="tab20", s=18, edgecolor="k",
               lw=0.3)
    ax.set_title(f"(c) {len(cen)} cluster accelerations", fontsize=8)
    ax.set_xlabel("acc x (m/s²)")
    ax = axes[3]
    ax.scatter(deg(sub[:, 2]), deg(sub[:, 3]), s=1, color="0.8")
    ax.scatter(deg(cen[:, 2]), deg(cen[:, 3]), c=np.arange(len(cen)), cmap="tab20", s=18,
               edgecolor="k", lw=0.3)
    ax.set_title("(d) cluster commands", fontsize=8)
    ax.set_xlabel("command x (deg)")
    ax.set_ylabel("command y (deg)")
    for a in axes[1:]:
        a.grid(alpha=0.3)
    fig.suptitle("figure 4.9: learning the board's dynamics without a model", fontsize=10)
    fig.tight_layout()
    figs.save(fig, "fig_4_09_dynamics", "random commands, induced accelerations and their "
              f"k-means clusters ({n_commands} commands, {len(cen)} clusters)")


# ---------------------------------------------------------------------------- controllers
def trajectory_figures(figs: FigureSet, layout: str, controllers: Sequence[str],
                       episodes: int = 1, overrides: Sequence[str] = ()) -> None:
    """Figures 4.8, 4.10, 4.11: each controller behind the convex planner (``trajectory.png`` of
    ``experiments.run``)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from controllers import MissingCheckpoint
    from experiments.runner import run

    for name in controllers:
        GlobalHydra.instance().clear()
        with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
            cfg = compose("run", overrides=[f"maze={layout}", "+planner=convex",
                                            f"controller={name}", f"episodes={episodes}",
                                            "progress=false", *overrides])
        GlobalHydra.instance().clear()
        with tempfile.TemporaryDirectory() as tmp:
            try:
                result = run(cfg, out_dir=tmp, verbose=False)
            except MissingCheckpoint as exc:
                figs.note(f"{name}: skipped ({exc})")
                continue
            number = TRAJECTORY_FIGURES.get(name, name)
            path = figs.out / f"fig_{number}_trajectory_{name}.png"
            shutil.copyfile(Path(tmp) / "trajectory.png", path)
        s = result["summary"]
        figs.add(path, f"{name} controller behind the convex planner on {layout}: planned path "
                 f"(orange), waypoints, ball path (blue); success {s['success_rate']:.0%}, "
                 f"wall hits {s['wall_hits']}")


def training_figures(figs: FigureSet, run_dir: str | Path | None) -> None:
    """Figures 4.12-4.14 from a training run's TensorBoard events, if given."""
    if run_dir is None:
        figs.note("4.12-4.14 (training curves): skipped; give --tb <train run dir>")
        return
    from experiments.tensorboard import plot, read_scalars

    try:
        written = plot(read_scalars(run_dir), figs.out / "_training", title=Path(run_dir).name)
    except FileNotFoundError as exc:
        figs.note(f"4.12-4.14 (training curves): skipped ({exc})")
        return
    numbers = {"success_rate": "4_12", "episode_length": "4_13", "losses": "4_14"}
    for p in written:
        path = figs.out / f"fig_{numbers.get(p.stem, p.stem)}_{p.stem}.png"
        shutil.move(p, path)
        figs.add(path, f"training curve {p.stem.replace('_', ' ')} of {run_dir}")
    shutil.rmtree(figs.out / "_training", ignore_errors=True)


def make_figures(out: str | Path, layouts: Sequence[str] = ("classic", "rooms", "spiral"),
                 controllers: Sequence[str] | None = None, tb: str | Path | None = None,
                 n_commands: int = 1500, dpi: int = 90,
                 run_overrides: Sequence[str] = ()) -> Path:
    """Write every figure into ``out``; returns the path of ``index.md``."""
    import matplotlib

    matplotlib.use("Agg")
    from controllers import available
    from maze import Maze

    figs = FigureSet(Path(out), dpi)
    mazes = [Maze.named(n) for n in layouts]
    planner_figures(figs, mazes)
    dynamics_figure(figs, n_commands=n_commands)
    ctl = list(controllers) if controllers is not None else available()
    trajectory_figures(figs, layouts[0], ctl, overrides=run_overrides)
    training_figures(figs, tb)
    return figs.write_index()


def main(argv: Sequence[str] | None = None) -> int:
    from maze import Maze

    parser = argparse.ArgumentParser(prog="python -m experiments.figures",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="outputs/figures",
                        help="output folder (default: outputs/figures)")
    parser.add_argument("--layouts", nargs="+", default=["classic", "rooms", "spiral"],
                        help="built-in layouts; the first is the reference's figures' layout")
    parser.add_argument("--controllers", nargs="+", default=None,
                        help="controllers of the trajectory figures (default: every one)")
    parser.add_argument("--tb", default=None, help="a training run dir (figures 4.12-4.14)")
    parser.add_argument("--n-commands", type=int, default=1500,
                        help="random commands of the dynamics samples (figure 4.9)")
    parser.add_argument("--dpi", type=int, default=90)
    args = parser.parse_args(argv)
    unknown = [n for n in args.layouts if n not in Maze.names()]
    if unknown:
        parser.error(f"unknown layout(s) {unknown}; known: {', '.join(Maze.names())}")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    index = make_figures(args.out, args.layouts, args.controllers, args.tb, args.n_commands,
                         args.dpi)
    print(index.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
