"""experiments.figures: the reference's chapter-4 figures from real graphs, samples and runs."""

from __future__ import annotations

import pytest
from torch.utils.tensorboard import SummaryWriter

from experiments import figures


def test_figures_of_one_layout_and_a_training_run(tmp_path):
    tb = tmp_path / "train"
    writer = SummaryWriter(str(tb))
    for step, (success, actor) in enumerate([(0.1, 1.0), (0.4, 0.6), (0.8, 0.3)]):
        writer.add_scalar("eval/success_rate", success, step * 1000)
        writer.add_scalar("losses/actor", actor, step * 1000)
        writer.add_scalar("losses/critic", actor / 2, step * 1000)
    writer.close()
    out = tmp_path / "figs"
    index = figures.make_figures(out, layouts=["rooms"], controllers=["direction"], tb=tb,
                                 n_commands=300, dpi=50, run_overrides=["max_steps=300"])
    names = {p.name for p in out.glob("*.png")}
    for expected in ("fig_4_01_curiosity.png", "fig_4_02_convex.png", "fig_4_03_blur.png",
                     "fig_4_04_attraction_points.png", "fig_4_05_attraction_graph.png",
                     "fig_4_06_centres_vs_attraction.png", "fig_4_07_growers.png",
                     "fig_planners_all.png", "fig_4_09_dynamics.png",
                     "fig_4_08_trajectory_direction.png", "fig_4_12_success_rate.png",
                     "fig_4_14_losses.png"):
        assert expected in names
    assert not any(n.startswith("fig_4_15") for n in names)  # appendix: several layouts only
    assert "fig_4_13_episode_length.png" not in names  # no episode-length scalars logged
    text = index.read_text()
    assert text.count("\n- `") == len(names)
    assert "direction controller behind the convex planner on rooms" in text


def test_training_figures_are_skipped_with_a_note_without_events(tmp_path):
    figs = figures.FigureSet(tmp_path, dpi=50)
    figures.training_figures(figs, None)
    figures.training_figures(figs, tmp_path / "empty")
    notes = [caption for name, caption in figs.entries if not name]
    assert len(notes) == 2 and "skipped" in notes[0] and "no TensorBoard event files" in notes[1]


def test_unknown_layout_is_refused(capsys):
    with pytest.raises(SystemExit):
        figures.main(["--layouts", "classic", "mordor"])
    assert "unknown layout(s) ['mordor']" in capsys.readouterr().err
