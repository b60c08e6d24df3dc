"""TensorBoard run names and the HParams plugin (experiments/tensorboard.py), read back from the
event files a run and a training write."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize
from hydra.core.global_hydra import GlobalHydra
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.plugins.hparams import plugin_data_pb2

from experiments.tensorboard import run_name


def session(tb_dir: Path) -> tuple[dict, set[str]]:
    """The HParams session's values and every scalar tag of the events under ``tb_dir``."""
    values, tags = {}, set()
    for path in tb_dir.rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(path))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
        try:
            content = acc.PluginTagToContent("hparams")
        except KeyError:  # the scalars' file
            content = {}
        if "_hparams_/session_start_info" in content:
            data = plugin_data_pb2.HParamsPluginData.FromString(
                content["_hparams_/session_start_info"])
            for k, v in data.session_start_info.hparams.items():
                values[k] = getattr(v, v.WhichOneof("kind"))
    return values, tags


def test_run_names_say_what_ran(compose_cfg):
    assert run_name(compose_cfg("run", ["maze=spiral", "+planner=convex", "controller=pid",
                                        "seed=3"])) == "spiral-convex-pid-s3"
    assert run_name(compose_cfg("run", ["controller=mpc"])) == "classic-flat-mpc-s0"
    assert run_name(compose_cfg("run", ["maze=file", "maze.path=/x/my board.txt"])) \
        == "my_board-flat-cmpc-s0"


def test_a_trainings_name_has_task_rl_and_seed():
    GlobalHydra.instance().clear()
    with initialize(version_base="1.3", config_path="../../configs"):
        cfg = compose("train", ["task=local_vel", "rl=ddpg_vel", "seed=2"],
                      return_hydra_config=True)
    GlobalHydra.instance().clear()
    assert run_name(cfg) == "local_vel-ddpg_vel-s2"


@pytest.mark.slow
def test_a_run_writes_its_hparams_and_scalars_under_its_name(compose_cfg, tmp_path):
    from experiments.runner import run

    cfg = compose_cfg("run", ["+planner=convex", "controller=pid", "episodes=1", "seed=4",
                              "progress=false"])
    result = run(cfg, tmp_path, verbose=False)
    tb = tmp_path / "tb" / "classic-convex-pid-s4"
    values, tags = session(tb)
    assert values["controller.name"] == "pid" and values["maze.name"] == "classic"
    assert values["planner.name"] == "convex" and values["seed"] == 4
    assert values["sim.max_tilt_deg"] == pytest.approx(float(cfg.sim.max_tilt_deg))
    assert {"hparams/success_rate", "hparams/wall_hits", "run/success",
            "eval/success_rate"} <= tags
    acc = EventAccumulator(str(next(tb.glob("*.hparams"))))
    acc.Reload()
    (event,) = acc.Scalars("hparams/success_rate")
    assert event.value == pytest.approx(result["summary"]["success_rate"])


@pytest.mark.slow
def test_a_training_writes_its_hparams(compose_cfg, tmp_path):
    from experiments.training import run_training

    cfg = compose_cfg("train", [
        "task=local", "task.layouts=[open]", "task.generated=[]", "task.budget.n_epochs=1",
        "task.budget.n_cycles=1", "task.budget.n_episodes_per_cycle=1", "task.budget.n_batches=2",
        "task.budget.n_eval_episodes=2", "final_eval_episodes=2", "rl.agent.hidden_sizes=[16]",
        "rl.replay.capacity=8", "rl.schedule.batch_size=8", "progress=false", "seed=1"])
    info = run_training(cfg, tmp_path)
    (tb,) = list((tmp_path / "tb").iterdir())
    assert tb.name == "local-rl-s1"  # composed without Hydra's run: the rl choice is unknown
    values, tags = session(tb)
    assert values["task.name"] == "local" and values["rl.agent.hidden_sizes"] == "[16]"
    assert values["task.budget.n_epochs"] == 1
    assert {"hparams/best_success", "hparams/final_success", "eval/success_rate"} <= tags
    acc = EventAccumulator(str(next(tb.glob("*.hparams"))))
    acc.Reload()
    (event,) = acc.Scalars("hparams/best_success")
    assert event.value == pytest.approx(info["best_success"])
