"""Pictures of the board: top-down layout drawings with overlays, and episode videos.

Everything that draws lives here (planners and controllers never plot). Drawings use matplotlib
with the Agg backend, in world metres, so overlays (points, polylines, graphs, trajectories) are
given in the same coordinates the rest of the code uses. The start is red and the goal green, as in
the reference's figures 4.8-4.11.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from maze.layout import Maze  # noqa: E402

WALL_COLOR = "#3b2f2f"
FLOOR_COLOR = "#e9dcc0"
HOLE_COLOR = "#111111"
START_COLOR = "#d62728"
GOAL_COLOR = "#2ca02c"
FRAME_SHARE = 0.012  # the drawn frame around the playing area, share of its larger side


def draw_layout(
    ax: Axes,
    maze: Maze,
    start_xy=None,
    goal_xy=None,
    title: str | None = None,
    hole_radius: float | None = None,
    course: bool = True,
    scale: bool = True,
) -> Axes:
    """Draw the board of ``maze`` on ``ax`` in world metres: floor, walls, frame, holes (discs, or
    a grid's hole cells), the course if it has one, start and goal.

    Args:
        ax: matplotlib axes to draw on.
        maze: the layout or metric board (drawn from its geometry).
        start_xy: ``(2,)`` start point in metres; default the layout's start, if any.
        goal_xy: ``(2,)`` goal point in metres; default the layout's goal, if any.
        title: optional axes title.
        hole_radius: accepted for older callers and ignored (holes have their own radii).
        course: draw the layout's course (dotted) when it has one.
        scale: draw a scale bar in metres under the board.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    del hole_radius
    g = maze.geometry
    w, h = g.size
    frame = FRAME_SHARE * max(w, h)
    ax.add_patch(Rectangle((-w / 2 - frame, -h / 2 - frame), w + 2 * frame, h + 2 * frame,
                           facecolor=WALL_COLOR, edgecolor="none", zorder=0))
    ax.add_patch(Rectangle((-w / 2, -h / 2), w, h, facecolor=FLOOR_COLOR, edgecolor="none",
                           zorder=0.1))
    if len(g.walls):
        rects = [Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, y0, x1, y1 in g.walls]
        # A hairline edge of the wall colour closes the anti-aliasing seams between boxes.
        ax.add_collection(PatchCollection(rects, facecolor=WALL_COLOR, edgecolor=WALL_COLOR,
                                          linewidths=0.3, zorder=0.5))
    holes = [Circle((x, y), r) for x, y, r in g.holes]
    holes += [Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, y0, x1, y1 in g.pits]
    if holes:
        ax.add_collection(PatchCollection(holes, facecolor=HOLE_COLOR, edgecolor="none",
                                          zorder=1))
    if course and g.course is not None:
        ax.plot(g.course[:, 0], g.course[:, 1], ls=":", color="#6a3d9a", lw=1.2, zorder=2.5,
                label=f"course ({len(g.course)} waypoints)")
    if start_xy is None:
        start_xy = maze.start_xy
    if goal_xy is None:
        goal_xy = maze.goal_xy
    if start_xy is not None:
        ax.plot(*start_xy, "o", color=START_COLOR, ms=9, mec="k", zorder=6, label="start")
    if goal_xy is not None:
        ax.plot(*goal_xy, "*", color=GOAL_COLOR, ms=15, mec="k", zorder=6, label="goal")
    ax.set_xlim(-w / 2 - frame, w / 2 + frame)
    ax.set_ylim(-h / 2 - frame, h / 2 + frame)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    if scale:
        draw_scale(ax, max(w, h))
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def _nice_length(span: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) near a fifth of ``span``, metres."""
    raw = span / 5.0
    base = 10 ** math.floor(math.log10(raw))
    return min((m * base for m in (1, 2, 5, 10)), key=lambda v: abs(v - raw))


def draw_scale(ax: Axes, span: float) -> None:
    """A scale bar of a round length in metres, just below the axes (it hides nothing)."""
    length = _nice_length(span)
    x0, x1 = ax.get_xlim()
    frac = length / (x1 - x0)
    text = f"{length * 100:g} cm" if length < 1 else f"{length:g} m"
    ax.plot([0.0, frac], [-0.02, -0.02], transform=ax.transAxes, color="k", lw=2.5,
            clip_on=False, solid_capstyle="butt")
    ax.text(frac + 0.02, -0.02, text, transform=ax.transAxes, va="center", ha="left",
            fontsize=7, clip_on=False)


def legend_outside(ax: Axes, fontsize: int = 7, ncol: int | None = None) -> None:
    """Put the axes' legend under the axes, where it hides no data."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    ncol = ncol or min(len(handles), 3)
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.05), ncol=ncol,
              fontsize=fontsize, frameon=False)


def draw_points(ax: Axes, points, color="tab:blue", size=20.0, marker="o", label=None, zorder=4):
    """Scatter ``(N, 2)`` world points."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    ax.scatter(pts[:, 0], pts[:, 1], s=size, c=color, marker=marker, label=label, zorder=zorder,
               edgecolors="k", linewidths=0.4)
    return ax


def draw_polyline(ax: Axes, points, color="tab:blue", lw=1.5, ls="-", label=None, zorder=3,
                  alpha=1.0):
    """Draw an ``(N, 2)`` polyline of world points."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw, ls=ls, label=label, zorder=zorder,
            alpha=alpha)
    return ax


def draw_edges(ax: Axes, nodes, edges, color="0.35", lw=0.8, zorder=2, alpha=0.8):
    """Draw undirected edges ``(E, 2)`` between ``(N, 2)`` world nodes as line segments."""
    from matplotlib.collections import LineCollection

    nodes = np.asarray(nodes, dtype=float).reshape(-1, 2)
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    if len(edges):
        segs = np.stack([nodes[edges[:, 0]], nodes[edges[:, 1]]], axis=1)
        ax.add_collection(LineCollection(segs, colors=color, linewidths=lw, zorder=zorder,
                                         alpha=alpha))
    return ax


def new_figure(
    n: int = 1, size: float = 4.0, ncols: int | None = None
) -> tuple[Figure, list[Axes]]:
    """A figure with ``n`` square panels (in up to ``ncols`` columns)."""
    ncols = min(n, ncols or n)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * nrows), squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.axis("off")
    return fig, flat[:n]


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Save ``fig`` to ``path`` (parents created) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return path


def layout_png(maze: Maze, path: str | Path, overlays: Iterable[dict] = (), title=None) -> Path:
    """Write a top-down PNG of ``maze`` with optional overlays.

    Args:
        maze: the layout.
        path: output file.
        overlays: dicts ``{"kind": "points" | "polyline", "data": (N, 2), **style}`` drawn in
            order, e.g. ``{"kind": "polyline", "data": traj, "color": "tab:blue"}``.
        title: optional title (default the layout's name).
    """
    fig, (ax,) = new_figure(1, size=5)
    draw_layout(ax, maze, title=title if title is not None else maze.name)
    for ov in overlays:
        ov = dict(ov)
        kind, data = ov.pop("kind"), ov.pop("data")
        if kind == "points":
            draw_points(ax, data, **ov)
        elif kind == "polyline":
            draw_polyline(ax, data, **ov)
        else:
            raise ValueError(f"unknown overlay kind {kind!r} (use 'points' or 'polyline')")
    return save_figure(fig, path)


def figure_to_rgb(fig: Figure) -> np.ndarray:
    """Render a matplotlib figure to an ``(H, W, 3)`` uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def write_video(frames: Sequence[np.ndarray], path: str | Path, fps: int = 25) -> Path:
    """Write ``(H, W, 3)`` uint8 frames to an MP4 (ffmpeg, shipped by imageio-ffmpeg) or a GIF.

    The format follows the suffix: ``.mp4`` or ``.gif``.
    """
    import imageio.v2 as imageio

    path = Path(path)
    if not len(frames):
        raise ValueError(f"{path}: no frames to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        # H.264 wants even frame sizes; pad by one pixel where needed.
        def even(f):
            h, w = f.shape[:2]
            return np.pad(f, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")

        with imageio.get_writer(path, fps=fps, codec="libx264", quality=6,
                                macro_block_size=1) as writer:
            for f in frames:
                writer.append_data(even(np.asarray(f, dtype=np.uint8)))
    elif suffix == ".gif":
        imageio.mimsave(path, [np.asarray(f, dtype=np.uint8) for f in frames],
                        duration=1.0 / fps, loop=0)
    else:
        raise ValueError(f"{path}: unknown video format {suffix!r} (use .mp4 or .gif)")
    return path


# --- waypoint graphs ---
# Drawings of planners.WaypointGraph objects in the spirit of the reference's figures 4.1-4.6:
# regions outlined in red, centres dark green, gateways light green, attraction points cyan,
# samples / cells / fixations blue, and a planned path on top. The graph is duck-typed (nodes,
# edges, kinds, regions, cspace) so this module still imports nothing from planners.

NODE_STYLES = {
    "centre": dict(color="#1b7f3b", size=28.0, marker="o"),
    "gateway": dict(color="#9be29b", size=18.0, marker="D"),
    "attraction": dict(color="#00d5e0", size=34.0, marker="o"),
    "sample": dict(color="#4c72b0", size=10.0, marker="o"),
    "cell": dict(color="#4c72b0", size=6.0, marker="s"),
    "fixation": dict(color="#8e44ad", size=22.0, marker="o"),
    "course": dict(color="#e377c2", size=14.0, marker="o"),
}


def _region_outlines(graph) -> list[np.ndarray]:
    """World-metre polygons outlining each region of ``graph`` (pixels of its C-space)."""
    import cv2

    cs = graph.cspace
    out = []
    for pix in graph.regions:
        if not len(pix):
            continue
        lo = pix.min(axis=0)
        hi = pix.max(axis=0)
        mask = np.zeros((hi[0] - lo[0] + 3, hi[1] - lo[1] + 3), dtype=np.uint8)
        mask[pix[:, 0] - lo[0] + 1, pix[:, 1] - lo[1] + 1] = 1
        # Upsample x2 so the contour runs along pixel edges rather than through pixel centres.
        big = np.kron(mask, np.ones((2, 2), dtype=np.uint8))
        contours, _ = cv2.findContours(big, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for cnt in contours:
            xy = cnt.reshape(-1, 2).astype(float)
            rc = np.stack([xy[:, 1], xy[:, 0]], axis=1) / 2.0 + lo - 1 + 0.25
            poly = cs.to_world(rc)
            out.append(np.vstack([poly, poly[:1]]))
    return out


def draw_graph(ax: Axes, graph, maze: Maze | None = None, path=None, show_regions: bool = True,
               show_edges: bool = True, title: str | None = None, path_color: str = "#ff7f0e",
               legend: bool = False, muted: bool = False) -> Axes:
    """Draw a waypoint graph (and optionally the layout and a planned path) on ``ax``.

    Args:
        ax: matplotlib axes.
        graph: a ``planners.WaypointGraph``.
        maze: layout drawn underneath (default: none, e.g. when already drawn).
        path: ``(K, 2)`` world points of a planned path, drawn on top.
        show_regions: outline the graph's regions (red, as in reference figure 4.2).
        show_edges: draw the edges.
        title: axes title.
        path_color: colour of the path.
        legend: add a legend of node kinds.
        muted: draw the graph as light context under other data (grey edges and small grey
            nodes below a trajectory, one legend entry), without its regions.
    """
    if muted:
        if len(graph.edges):
            draw_edges(ax, graph.nodes, graph.edges, color="0.7", lw=0.3, zorder=1.6, alpha=0.6)
        if len(graph.nodes):
            draw_points(ax, graph.nodes, color="0.55", size=3, zorder=1.7,
                        label=f"graph ({len(graph.nodes)} nodes)")
        return ax
    if maze is not None:
        start = path[0] if path is not None and len(path) else None
        goal = path[-1] if path is not None and len(path) else None
        draw_layout(ax, maze, start_xy=start, goal_xy=goal, title=title)
    elif title:
        ax.set_title(title, fontsize=10)
    if show_regions:
        for poly in _region_outlines(graph):
            ax.plot(poly[:, 0], poly[:, 1], color="#d62728", lw=0.6, zorder=1.5, alpha=0.8)
    if show_edges and len(graph.edges):
        lw = 0.8 if len(graph.nodes) < 500 else 0.4
        draw_edges(ax, graph.nodes, graph.edges, color="0.25", lw=lw, zorder=2)
    kinds = np.asarray(graph.kinds)
    small = len(graph.nodes) > 500
    for kind, style in NODE_STYLES.items():
        sel = kinds == kind
        if sel.any():
            st = dict(style)
            if small:
                st["size"] = st["size"] / 3
            draw_points(ax, graph.nodes[sel], label=f"{kind} ({int(sel.sum())})", zorder=4, **st)
    if path is not None and len(path):
        draw_polyline(ax, path, color=path_color, lw=2.0, zorder=5, label="plan")
    if legend:
        legend_outside(ax)
    return ax


def graph_png(graph, maze: Maze, path_file: str | Path, planned=None, title=None) -> Path:
    """Write a PNG of ``graph`` over ``maze`` with an optional planned ``(K, 2)`` path."""
    fig, (ax,) = new_figure(1, size=6)
    name = title if title is not None else f"{graph.name} on {maze.name}"
    draw_graph(ax, graph, maze, path=planned, title=name, legend=True)
    return save_figure(fig, path_file)
