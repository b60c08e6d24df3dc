"""Charts of results: the drawing half of the reports (boards are drawn by :mod:`maze.render`).

- :func:`run_trajectories`: a run's episodes, each panel the board with plan, waypoints and the
  ball's path (``trajectory.png`` of ``experiments.run``);
- :func:`bars`: one horizontal bar per agent and metric, coloured by controller (``bars.png``);
- :func:`success_vs_size`: success rate against layout size, a line per agent;
- :func:`thumbnail_grid`: first episodes of agents (rows) on layouts (columns), in pages
  (``trajectories.png``);
- :func:`training_curves`: TensorBoard scalars of a training run against training steps.

Every function takes plain data (tables, arrays, file paths) and returns the figure or the files
it wrote; discovery and aggregation stay with the callers (``experiments.report``). Legends sit
outside the axes, so they never hide data. The module keeps matplotlib's backend (a notebook
shows the figures inline); scripts that only write files select ``Agg``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = ["bars", "first_panel", "run_trajectories", "success_vs_size", "thumbnail_grid",
           "training_curves"]

# Metrics of bars.png: (column of the table, panel title).
BAR_PANELS = [("success_rate", "success rate"), ("median_time_to_goal_s", "time to goal (s)"),
              ("wall_hits", "wall hits / episode"),
              ("path_ratio", "path ratio (1 = shortest)")]
# Panels drawn as dots on an axis fitted to the data, with the axis' (floor, ceiling).
DOT_PANELS = {"success_rate": (0.0, 1.02), "path_ratio": (0.98, None)}


def _save(fig: Figure, path: str | Path | None, dpi: int) -> None:
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        # "tight" keeps the legends placed outside the axes inside the picture.
        fig.savefig(path, dpi=dpi, bbox_inches="tight")


# ---------------------------------------------------------------------------- one run
def run_trajectories(path: str | Path, maze, graph, episodes: Sequence[dict],
                     tracks: Sequence[dict], dpi: int = 110) -> Path:
    """``trajectory.png`` of a run: per episode, graph, plan, waypoints and the ball's path.

    Each panel's title carries the episode's outcome, its simulated time and its wall hits; one
    legend for all panels sits below them.

    Args:
        path: the PNG to write.
        maze: the layout.
        graph: the planner's waypoint graph, or None (flat baseline).
        episodes: per episode ``episode``, ``success``, ``reason``, ``start``, ``goal``,
            ``steps``, ``time_to_goal_s``, ``wall_hits``.
        tracks: per episode ``paths`` (the plans, first one first, each ``(K, 2)`` m),
            ``executed`` (``(T, 2)`` ball positions, m), optionally ``speeds`` (``(T,)``
            m/s: the path is then coloured by the ball's speed, with a colour bar) and
            ``events`` (``(step, kind, (x, y))``: wall hits and the fall, marked in red).
        dpi: resolution.
    """
    from maze import render

    fig, axes = render.new_figure(len(tracks), size=PANEL_IN, ncols=min(3, len(tracks)))
    all_speeds = [np.asarray(t["speeds"]) for t in tracks if t.get("speeds") is not None
                  and len(t["speeds"])]
    vmax = max(float(np.percentile(np.concatenate(all_speeds), 99)), 0.05) if all_speeds else 1
    coloured = []
    for ax, ep, tr in zip(axes, episodes, tracks, strict=True):
        status = "ok" if ep["success"] else (ep.get("reason") or "failed")
        seconds = ep.get("time_to_goal_s")
        when = f"{seconds:.2f} s" if seconds is not None else f"{ep.get('steps', 0)} steps"
        title = (f"{maze.name}: episode {ep['episode']} ({status})\n"
                 f"{when}, {ep.get('wall_hits', 0)} wall hits")
        render.draw_layout(ax, maze, start_xy=ep["start"], goal_xy=ep["goal"], title=title)
        ax.title.set_fontsize(9)
        if graph is not None:  # muted and under the ball's path: context, not the subject
            render.draw_graph(ax, graph, muted=True)
        for k, plan in enumerate(tr["paths"]):
            first = k == 0
            render.draw_polyline(ax, plan, color="tab:orange", lw=1.2 if first else 0.8,
                                 ls="--", alpha=1.0 if first else 0.6, zorder=2.7,
                                 label="plan" if first else ("replans" if k == 1 else None))
            render.draw_points(ax, plan[1:-1], color="tab:orange", size=8, zorder=2.8,
                               label="waypoints" if first else None)
        speeds = tr.get("speeds")
        if len(tr["executed"]) > 1 and speeds is not None and len(speeds) >= len(
                tr["executed"]) - 1:
            line = _speed_line(tr["executed"], np.asarray(speeds)[:len(tr["executed"]) - 1],
                               vmax)
            ax.add_collection(line)
            coloured.append(line)
        elif len(tr["executed"]):
            render.draw_polyline(ax, tr["executed"], color="tab:blue", lw=1.2, label="ball")
        _draw_events(ax, tr.get("events") or ())
    handles: dict[str, object] = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    # The legend gets a strip of its own below the panels (the panels keep their size, so a
    # report can cut the first panel out: first_panel); as many columns as fit the width.
    w, h = fig.get_size_inches()
    ncol = max(1, min(len(handles), int(w / 1.4)))
    legend_in = LEGEND_IN
    fig.set_size_inches(w, h + legend_in)
    # tight_layout under-counts two-line titles of equal-aspect panels side by side: keep a
    # margin for them.
    fig.tight_layout(rect=(0.0, legend_in / (h + legend_in), 1.0, 1.0 - 0.2 / (h + legend_in)))
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="lower center",
                   bbox_to_anchor=(0.5, 0.72 / (h + legend_in)), ncol=ncol,
                   fontsize=8, frameon=False)
    if coloured:  # a horizontal colour bar at the bottom of the legend strip
        total = h + legend_in
        cax = fig.add_axes((0.3, 0.42 / total, 0.4, 0.1 / total))
        bar = fig.colorbar(coloured[0], cax=cax, orientation="horizontal")
        bar.set_label("ball speed (m/s)", fontsize=8)
        bar.ax.tick_params(labelsize=7)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _draw_events(ax, events) -> None:
    """Wall contacts (small red crosses) and the fall (a large red X) of one episode:
    ``(step, kind, (x, y))`` with kind ``hit``, ``hole`` or ``fell``."""
    hits = np.array([p for _, kind, p in events if kind == "hit"], dtype=float).reshape(-1, 2)
    if len(hits):
        ax.scatter(hits[:, 0], hits[:, 1], marker="x", s=16, c="#d62728", linewidths=1.0,
                   zorder=6, label="wall hit")
    for _, kind, p in events:
        if kind in ("hole", "fell"):
            ax.scatter([p[0]], [p[1]], marker="X", s=130, c="#d62728", edgecolors="k",
                       linewidths=0.8, zorder=7,
                       label="fell into a hole" if kind == "hole" else "fell off the board")


def _speed_line(points: np.ndarray, speeds: np.ndarray, vmax: float):
    """The ball's path as line segments coloured by its speed (viridis, 0 to ``vmax`` m/s)."""
    from matplotlib.collections import LineCollection

    pts = np.asarray(points, dtype=float)
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    line = LineCollection(segs, cmap="viridis", norm=plt.Normalize(0.0, vmax), linewidths=1.6,
                          zorder=3)
    line.set_array(speeds[:len(segs)])
    return line


PANEL_IN = 4.5  # side of a panel of run_trajectories, inches
LEGEND_IN = 1.2  # height of its legend strip (legend and speed colour bar), inches


def first_panel(image: np.ndarray, episodes: int) -> np.ndarray:
    """Episode 0's panel of a :func:`run_trajectories` picture of ``episodes`` episodes."""
    ncols = max(1, min(3, episodes))
    nrows = max(1, math.ceil(episodes / ncols))
    panels_in = PANEL_IN * nrows
    body = image[: round(image.shape[0] * panels_in / (panels_in + LEGEND_IN))]
    h, w = body.shape[0] // nrows, body.shape[1] // ncols
    return body[:h, :w]


# ---------------------------------------------------------------------------- sweeps
def bars(table, labels: Sequence[str], controllers: Sequence[str], seeds: int,
         path: str | Path | None = None, dpi: int = 100) -> Figure:
    """One row per agent: success and path ratio as dots on axes fitted to the data (their
    differences are small next to their size), time to goal and wall hits as bars from zero.

    Args:
        table: one row per agent with the :data:`BAR_PANELS` columns and their ``<col>_sd``
            (standard deviation over seeds); a pandas DataFrame.
        labels: the agents' names, one per row.
        controllers: each row's controller (the bar colour; a legend names the colours).
        seeds: the most seeds any agent has; error bars (sd over seeds) only from 2 on.
        path: where to save the PNG (none when None).
        dpi: resolution.
    """
    panels = [p for p in BAR_PANELS if p[0] in table]
    names = sorted(set(map(str, controllers)))
    colours = {c: plt.cm.tab10(i % 10) for i, c in enumerate(names)}
    height = 1.3 + 0.28 * len(table)
    fig, axes = plt.subplots(1, max(len(panels), 1), figsize=(3.0 * max(len(panels), 1),
                                                            height), sharey=True, squeeze=False)
    y = np.arange(len(table))
    for ax, (col, title) in zip(axes[0], panels, strict=False):
        values = table[col].astype(float).to_numpy()
        sd = f"{col}_sd"
        xerr = table[sd].astype(float).fillna(0.0).to_numpy() if seeds >= 2 and sd in table \
            else None
        colour = [colours[str(c)] for c in controllers]
        if col in DOT_PANELS:
            # Rates and ratios crowd near their best value: dots on an axis fitted to the data
            # show the differences that bars from zero would hide.
            ok = np.isfinite(values)
            for yi, v, e, c in zip(y[ok], values[ok], (xerr[ok] if xerr is not None else
                                                       [None] * int(ok.sum())), np.array(
                                       colour, dtype=object)[ok], strict=True):
                ax.errorbar(v, yi, xerr=e, fmt="o", color=c, ms=6, capsize=2 if e else 0)
            lo_v = values[ok] - (xerr[ok] if xerr is not None else 0.0)
            hi_v = values[ok] + (xerr[ok] if xerr is not None else 0.0)
            if ok.any():
                lo, hi = float(lo_v.min()), float(hi_v.max())
                pad = max(0.1 * (hi - lo), 0.01)
                floor, ceil = DOT_PANELS[col]
                ax.set_xlim(max(floor, lo - pad) if floor is not None else lo - pad,
                            min(ceil, hi + pad) if ceil is not None else hi + pad)
        else:
            ax.barh(y, np.nan_to_num(values), xerr=xerr, color=colour,
                    capsize=2 if xerr is not None else 0, height=0.7)
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(axis="x", alpha=0.3)
    axes[0][0].set_yticks(y, labels)
    axes[0][0].invert_yaxis()
    fig.tight_layout()
    patches = [matplotlib.patches.Patch(color=colours[c], label=c) for c in names]
    note = (f"error bars: sd over {seeds} seeds" if seeds >= 2
            else "one seed: no error bars")
    fig.legend(handles=patches, title=f"controller ({note})", loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=min(len(patches), 6), fontsize=7,
               title_fontsize=7, frameon=False)
    _save(fig, path, dpi)
    return fig


def success_vs_size(lines: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
                    layouts: Sequence[tuple[str, int]], path: str | Path | None = None,
                    dpi: int = 100) -> Figure:
    """Success rate against layout size, one line per agent (sd over seeds from 2 seeds on).

    Layouts are evenly spaced in order of their free cells (the built-in layouts' sizes cluster
    near 100 cells) and labelled with their cell counts.

    Args:
        lines: per agent ``(name, x, mean, sd)``: layout ranks (indices into ``layouts``),
            success means and standard deviations over seeds (NaN for one seed).
        layouts: ``(name, free cells)`` in order of size.
        path: where to save the PNG.
        dpi: resolution.
    """
    fig, ax = plt.subplots(figsize=(8.0, 3.8))
    markers = "os^vD<>px*h"
    for i, (name, x, mean, sd) in enumerate(lines):
        sd = np.asarray(sd, dtype=float)
        err = None if np.all(np.isnan(sd)) else np.nan_to_num(sd)
        ax.errorbar(np.asarray(x) + 0.04 * (i - len(lines) / 2), mean, yerr=err, capsize=2,
                    marker=markers[i % len(markers)], ms=4, lw=1, label=name, alpha=0.85,
                    color=plt.cm.tab20(i % 20))
    ax.set_xticks(range(len(layouts)), [f"{n}\n{int(c)} cells" for n, c in layouts], fontsize=8)
    ax.set_xlabel("layout, by free cells", fontsize=8)
    ax.set_ylabel("success rate", fontsize=8)
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    if lines:
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), framealpha=0.8)
    fig.tight_layout()
    _save(fig, path, dpi)
    return fig


def _trajectory_key(fig: Figure) -> None:
    """The marks of a trajectory panel (:func:`run_trajectories`), as one legend under a page
    of thumbnails too small to carry their own."""
    from matplotlib.lines import Line2D

    from maze import render

    handles = [
        Line2D([], [], color="tab:orange", ls="--", lw=1.2, label="plan"),
        Line2D([], [], color=plt.cm.viridis(0.7), lw=2.0, label="ball (colour: speed)"),
        Line2D([], [], color="#d62728", marker="x", ls="none", label="wall hit"),
        Line2D([], [], color="#d62728", marker="X", ms=9, mec="k", ls="none",
               label="fell into a hole"),
        Line2D([], [], color=render.START_COLOR, marker="o", ls="none", mec="k", label="start"),
        Line2D([], [], color=render.GOAL_COLOR, marker="*", ms=10, ls="none", mec="k",
               label="goal"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 0.0))


def thumbnail_grid(cells: Mapping[tuple[int, int], np.ndarray | str | None],
                   agents: Sequence[Sequence[str]], layouts: Sequence[str],
                   path: str | Path | None = None, dpi: int = 100, max_rows: int = 8,
                   max_cols: int = 6, panel: float = 2.4) -> list[Figure]:
    """Thumbnails of agents (rows) on layouts (columns), in pages of at most
    ``max_rows`` x ``max_cols`` panels of ``panel`` inches, so each stays readable.

    Args:
        cells: ``(row, col) -> image`` (an ``(H, W, 3|4)`` array), ``"failed"``, or None (no
            run); missing keys are empty panels.
        agents: each row's agent name parts (e.g. planner, controller).
        layouts: the column names.
        path: the first page's PNG; further pages get ``_2``, ``_3``, ... before the suffix.
        dpi: resolution.
        max_rows: agents per page.
        max_cols: layouts per page.
        panel: side of a panel, inches.

    Returns:
        The pages' figures.
    """
    row_pages = [range(i, min(i + max_rows, len(agents)))
                 for i in range(0, max(len(agents), 1), max_rows)]
    col_pages = [range(j, min(j + max_cols, len(layouts)))
                 for j in range(0, max(len(layouts), 1), max_cols)]
    figures = []
    for rows in row_pages:
        for cols in col_pages:
            nr, nc = max(len(rows), 1), max(len(cols), 1)
            fig, axes = plt.subplots(nr, nc, figsize=(panel * nc + 1.2, panel * nr + 0.4),
                                     squeeze=False)
            for ax in axes.ravel():
                ax.set_axis_off()
            for i, r in enumerate(rows):
                for j, c in enumerate(cols):
                    ax = axes[i][j]
                    if i == 0:
                        ax.set_title(layouts[c], fontsize=9)
                    if j == 0:
                        ax.text(-0.05, 0.5, "\n".join(agents[r]), transform=ax.transAxes,
                                ha="right", va="center", fontsize=8)
                    img = cells.get((r, c))
                    if isinstance(img, str):
                        ax.text(0.5, 0.5, img, ha="center", va="center", color="tab:red",
                                fontsize=9, transform=ax.transAxes)
                    elif img is not None:
                        ax.imshow(img)
            fig.tight_layout(pad=0.3, rect=(0.0, 0.5 / (panel * nr + 0.4), 1.0, 1.0))
            _trajectory_key(fig)
            figures.append(fig)
    if path is not None:
        path = Path(path)
        for k, fig in enumerate(figures):
            target = path if k == 0 else path.with_name(f"{path.stem}_{k + 1}{path.suffix}")
            _save(fig, target, dpi)
    return figures


# ---------------------------------------------------------------------------- training
# name -> (tags, y label): the PNGs of training_curves.
TRAINING_PLOTS = {
    "success_rate": (("eval/success_rate",), "evaluation success rate"),
    "episode_length": (("charts/episode_length", "eval/episode_length",
                        "charts/episodes_per_epoch"), "episode length (steps)"),
    "losses": (("losses/actor", "losses/critic"), "loss"),
}


def training_curves(scalars: Mapping[str, tuple[np.ndarray, np.ndarray]], out_dir: str | Path,
                    title: str = "", dpi: int = 100) -> list[Path]:
    """Writes the PNGs of :data:`TRAINING_PLOTS` whose tags are in ``scalars``.

    Args:
        scalars: ``tag -> (steps (N,), values (N,))``.
        out_dir: where the PNGs go.
        title: prefix of each plot's title (e.g. the run's folder name).
        dpi: resolution.

    Returns:
        The written paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (tags, ylabel) in TRAINING_PLOTS.items():
        present = [t for t in tags if t in scalars]
        if not present:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5))
        twin = None
        for tag in present:
            steps, values = scalars[tag]
            # Episodes per epoch live on another scale: a second axis.
            target = ax
            if tag == "charts/episodes_per_epoch":
                twin = twin or ax.twinx()
                target = twin
                target.set_ylabel("episodes per epoch")
            target.plot(steps, values, marker="o", ms=3, lw=1.2, label=tag,
                        color=f"C{tags.index(tag)}")
        ax.set_xlabel("training steps (agent actions)")
        ax.set_ylabel(ylabel)
        if name == "success_rate":
            ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        if twin is not None:
            extra = twin.get_legend_handles_labels()
            handles, labels = handles + extra[0], labels + extra[1]
        ax.set_title(f"{title} {name.replace('_', ' ')}".strip(), fontsize=9)
        fig.tight_layout()
        fig.legend(handles, labels, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                   ncol=min(len(labels), 3), frameon=False)
        path = out / f"{name}.png"
        _save(fig, path, dpi)
        plt.close(fig)
        written.append(path)
    return written


def page_count(n_agents: int, n_layouts: int, max_rows: int = 8, max_cols: int = 6) -> int:
    """Pages :func:`thumbnail_grid` draws for a grid of that many agents and layouts."""
    return math.ceil(max(n_agents, 1) / max_rows) * math.ceil(max(n_layouts, 1) / max_cols)
