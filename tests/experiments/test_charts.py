"""experiments/charts.py: legends outside the data, honest error bars, readable thumbnails."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402

from experiments import charts  # noqa: E402
from maze import Maze  # noqa: E402


def _table(seeds: int) -> pd.DataFrame:
    rows = []
    for planner, ctl, s in (("convex", "mpc", 1.0), ("convex", "pid", 0.8), ("astar", "mpc", 0.9)):
        row = {"planner": planner, "controller": ctl}
        for col, _ in charts.BAR_PANELS:
            row[col], row[f"{col}_sd"] = s, (0.1 if seeds > 1 else np.nan)
        rows.append(row)
    return pd.DataFrame(rows)


def _overlaps(fig, artist, ax) -> bool:
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return artist.get_window_extent(r).overlaps(ax.get_window_extent(r))


@pytest.mark.parametrize("seeds", [1, 3])
def test_bars_name_their_colours_and_show_error_bars_only_over_seeds(seeds):
    table = _table(seeds)
    fig = charts.bars(table, ["a", "b", "c"], table["controller"].tolist(), seeds)
    legend = fig.legends[0]
    assert sorted(t.get_text() for t in legend.get_texts()) == ["mpc", "pid"]
    colours = {tuple(np.round(p.get_facecolor(), 3)) for p in fig.axes[1].patches}
    assert len(colours) == 2
    # Error bars draw line collections beside the bars; none with a single seed.
    assert bool(fig.axes[1].collections) == (seeds > 1)
    # Success rates of 0.8-1.0 are dots on an axis that shows their differences, not bars
    # from zero; time to goal keeps bars from zero.
    assert not fig.axes[0].patches and fig.axes[0].get_xlim()[0] > 0.5
    assert fig.axes[1].get_xlim()[0] == 0.0
    assert ("one seed: no error bars" in legend.get_title().get_text()) == (seeds == 1)
    for ax in fig.axes:
        assert not _overlaps(fig, legend, ax)
    plt.close(fig)


def test_success_vs_size_keeps_its_legend_off_the_axes():
    lines = [("convex + mpc", np.array([0, 1]), np.array([1.0, 0.9]), np.array([0.0, 0.1])),
             ("astar + mpc", np.array([0, 1]), np.array([0.8, 0.7]), np.array([np.nan] * 2))]
    fig = charts.success_vs_size(lines, [("open", 144), ("large", 400)])
    ax = fig.axes[0]
    assert not _overlaps(fig, ax.get_legend(), ax)
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert bars[0].has_yerr and not bars[1].has_yerr  # one seed: no error bar
    plt.close(fig)


def test_thumbnails_are_paginated_and_large_enough(tmp_path):
    agents = [(f"p{i}", "mpc") for i in range(10)]
    layouts = [f"layout{j}" for j in range(14)]
    img = np.ones((40, 40, 3))
    cells = {(i, j): img for i in range(10) for j in range(14)}
    cells[(0, 0)] = "failed"
    pages = charts.thumbnail_grid(cells, agents, layouts, tmp_path / "t.png", max_rows=8,
                                  max_cols=6)
    assert len(pages) == charts.page_count(10, 14) == 2 * 3
    assert (tmp_path / "t.png").is_file() and (tmp_path / "t_6.png").is_file()
    for fig in pages:
        w, h = fig.get_size_inches()
        n_rows, n_cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
        assert n_rows <= 8 and n_cols <= 6
        assert w / n_cols >= 2.4 and h / n_rows >= 2.4  # panels of at least 2.4 inches
        plt.close(fig)


def test_run_trajectories_title_time_and_hits_and_keep_the_legend_below(tmp_path):
    m = Maze.named("classic")
    start, goal = m.cell_to_world(m.start), m.cell_to_world(m.goal)
    eps = [{"episode": 0, "success": True, "reason": None, "start": start, "goal": goal,
            "steps": 412, "time_to_goal_s": 4.12, "wall_hits": 3},
           {"episode": 1, "success": False, "reason": "time limit", "start": start,
            "goal": goal, "steps": 3000, "time_to_goal_s": None, "wall_hits": 9}]
    track = {"paths": [np.stack([start, goal])], "executed": np.stack([start, start + 0.01])}
    captured = {}
    real_savefig = matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        captured["fig"] = fig
        fig.canvas.draw()
        captured["titles"] = [ax.get_title() for ax in fig.axes if ax.get_title()]
        r = fig.canvas.get_renderer()
        captured["overlap"] = any(fig.legends[0].get_window_extent(r).overlaps(
            ax.get_window_extent(r)) for ax in fig.axes if ax.get_title())
        return real_savefig(fig, *args, **kwargs)

    matplotlib.figure.Figure.savefig = keep
    try:
        path = charts.run_trajectories(tmp_path / "trajectory.png", m, None, eps, [track] * 2)
    finally:
        matplotlib.figure.Figure.savefig = real_savefig
    assert path.is_file()
    assert "4.12 s, 3 wall hits" in captured["titles"][0]
    assert "(time limit)" in captured["titles"][1] and "9 wall hits" in captured["titles"][1]
    assert not captured["overlap"]
    image = plt.imread(path)
    panel = charts.first_panel(image, 2)
    assert panel.shape[1] == image.shape[1] // 2 and panel.shape[0] < image.shape[0]
