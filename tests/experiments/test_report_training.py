import numpy as np
import pytest
from torch.utils.tensorboard import SummaryWriter

from experiments.report_training import main
from experiments.tensorboard import NoEvents, plot, read_scalars
from experiments.training import run_training
from tests.experiments.test_train import TINY

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_writes_the_plots_of_a_training_run(compose_cfg, tmp_path, capsys):
    run_training(compose_cfg("train", [*TINY, "task.budget.n_epochs=2"]), tmp_path)
    assert main([str(tmp_path)]) == 0
    for name in ("success_rate", "episode_length", "losses"):
        data = (tmp_path / f"{name}.png").read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 5000
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines()]
    assert [r[0] for r in rows if r and r[0].isdigit()] == ["1", "2"]  # one row per epoch


def test_reads_scalars_of_a_resumed_run_in_order(tmp_path):
    first = SummaryWriter(str(tmp_path / "tb"), filename_suffix=".a")
    for step, value in ((100, 0.1), (200, 0.2), (300, 0.9)):  # 300: logged after the checkpoint
        first.add_scalar("eval/success_rate", value, step)
    first.close()
    second = SummaryWriter(str(tmp_path / "tb"), filename_suffix=".b")
    for step, value in ((300, 0.3), (400, 0.4)):
        second.add_scalar("eval/success_rate", value, step)
    second.close()
    steps, values = read_scalars(tmp_path)["eval/success_rate"]
    np.testing.assert_array_equal(steps, [100, 200, 300, 400])
    np.testing.assert_allclose(values, [0.1, 0.2, 0.3, 0.4], rtol=1e-6)
    written = plot(read_scalars(tmp_path), tmp_path / "png")
    assert [p.name for p in written] == ["success_rate.png"]


def test_a_directory_without_events_is_refused(tmp_path, capsys):
    with pytest.raises(NoEvents, match="no TensorBoard event files"):
        read_scalars(tmp_path)
    assert main([str(tmp_path)]) == 2
    assert str(tmp_path) in capsys.readouterr().err
