"""The config tree: experiment files, launcher configs, and the errors of bad names."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import MissingConfigException
from hydra.utils import get_class

import controllers
import planners

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
EXPERIMENTS = sorted(p.stem for p in (CONFIGS / "experiment").glob("*.yaml"))
LAUNCHERS = sorted(p.stem for p in (CONFIGS / "hydra" / "launcher").glob("*.yaml"))


@pytest.fixture
def compose_full():
    """``compose_full(overrides)`` -> the run config with its ``hydra`` node."""
    GlobalHydra.instance().clear()
    with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
        yield lambda overrides=(): compose("run", overrides=list(overrides),
                                           return_hydra_config=True)
    GlobalHydra.instance().clear()


def test_the_experiments_of_the_readme_exist():
    assert {"planners", "controllers", "flat_vs_hierarchical", "ball_presets"} <= set(EXPERIMENTS)
    assert {"local", "slurm", "ray"} <= set(LAUNCHERS)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_files_are_global_deltas_with_a_sweep(compose_full, name):
    first = (CONFIGS / "experiment" / f"{name}.yaml").read_text().splitlines()[0]
    assert first.strip() == "# @package _global_"
    cfg = compose_full([f"experiment={name}"])
    params = cfg.hydra.sweeper.params
    assert params and all("," in str(v) for v in params.values())  # each key really sweeps
    assert cfg.hydra.launcher.n_jobs == 2  # parallel on the local machine by default
    assert name in cfg.hydra.sweep.dir


def test_planners_experiment_sweeps_every_planner_behind_one_controller(compose_full):
    cfg = compose_full(["experiment=planners"])
    swept = str(cfg.hydra.sweeper.params["+planner"]).split(",")
    # Every planner of a map; `course` follows a layout's own course, which the built-ins lack.
    assert sorted(swept) == [p for p in planners.available() if p != "course"]
    assert "controller" not in cfg.hydra.sweeper.params and cfg.controller.name == "mpc"


def test_controllers_experiment_sweeps_every_controller(compose_full):
    cfg = compose_full(["experiment=controllers"])
    swept = set(str(cfg.hydra.sweeper.params["controller"]).split(","))
    # ddpg included: its policy ships in checkpoints/ddpg_local_vel.pt.
    assert swept == set(controllers.available())
    assert cfg.planner.name == "convex"


def test_flat_vs_hierarchical_drops_the_planner_for_the_flat_agent(compose_full):
    flat = compose_full(["experiment=flat_vs_hierarchical", "agent=flat"])
    assert flat.planner is None
    two = compose_full(["experiment=flat_vs_hierarchical", "agent=two_level"])
    assert two.planner.name == "convex"


def test_ball_presets_sweeps_every_sim_preset(compose_full):
    cfg = compose_full(["experiment=ball_presets"])
    presets = {p.stem for p in (CONFIGS / "sim").glob("*.yaml")}
    assert set(str(cfg.hydra.sweeper.params["sim"]).split(",")) == presets


def test_unknown_experiment_is_refused_with_the_known_ones(compose_full):
    with pytest.raises(MissingConfigException, match="experiment/nope") as err:
        compose_full(["experiment=nope"])
    for name in EXPERIMENTS:
        assert name in str(err.value)


def test_local_launcher_is_joblib_with_two_processes(compose_full):
    cfg = compose_full(["hydra/launcher=local"])
    assert get_class(cfg.hydra.launcher._target_).__name__ == "JoblibLauncher"
    assert cfg.hydra.launcher.n_jobs == 2 and cfg.hydra.launcher.backend == "loky"


def test_slurm_launcher_composes_over_an_experiment(compose_full):
    cfg = compose_full(["experiment=planners", "hydra/launcher=slurm",
                        "hydra.launcher.partition=cpu"])
    launcher = cfg.hydra.launcher
    assert get_class(launcher._target_).__name__ == "SlurmLauncher"
    assert launcher.partition == "cpu" and launcher.cpus_per_task == 1
    assert str(launcher.submitit_folder).startswith(str(cfg.hydra.sweep.dir))
    assert "n_jobs" not in launcher  # the experiment's local launcher is replaced, not merged


def test_ray_launcher_composes_without_the_plugin(compose_full):
    cfg = compose_full(["experiment=controllers", "hydra/launcher=ray",
                        "hydra.launcher.ray.init.address=auto"])
    launcher = cfg.hydra.launcher
    assert launcher._target_ == "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
    assert launcher.ray.init.address == "auto" and launcher.ray.remote.num_cpus == 1
    if importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is None:
        with pytest.raises(ImportError):  # launching, not composing, needs the plugin
            get_class(launcher._target_)


@pytest.mark.skipif(importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None,
                    reason="the Ray launcher plugin is installed here")
def test_a_ray_sweep_without_the_plugin_names_the_package_to_install(tmp_path):
    import subprocess
    import sys

    from experiments.callbacks import LauncherMissing, check_launcher

    with pytest.raises(LauncherMissing, match="hydra/launcher=ray needs its Hydra plugin.*"
                                              "pip install hydra-ray-launcher"):
        check_launcher("hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher", "ray")
    check_launcher("hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher")
    proc = subprocess.run([sys.executable, "-m", "experiments.run", "-m", "hydra/launcher=ray",
                           f"hydra.sweep.dir={tmp_path}"], cwd=CONFIGS.parent,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert "pip install hydra-ray-launcher" in proc.stderr
    assert "Unknown plugin class" not in proc.stderr + proc.stdout


def test_every_entry_point_writes_under_outputs_and_reports_progress(compose_full):
    GlobalHydra.instance().clear()
    runs = {}
    with initialize_config_dir(version_base="1.3", config_dir=str(CONFIGS)):
        for name in ("run", "train", "plan"):
            cfg = compose(name, return_hydra_config=True)
            runs[name] = str(cfg.hydra.run.dir)
            callbacks = {c._target_ for c in cfg.hydra.callbacks.values()}
            assert {"experiments.callbacks.RecordFailure", "experiments.callbacks.CheckLauncher",
                    "experiments.callbacks.SweepProgress"} <= callbacks
    GlobalHydra.instance().clear()
    assert runs["run"].startswith("outputs/run/")
    assert runs["train"].startswith("outputs/train/")
    assert runs["plan"].startswith("outputs/plan/")


def test_the_notebook_extra_installs_jupyterlab_and_the_handbook_says_how():
    import configparser

    setup = configparser.ConfigParser()
    setup.read(CONFIGS.parent / "setup.cfg")
    extras = setup["options.extras_require"]
    assert "jupyterlab" in extras["notebook"]
    assert "jupyterlab" not in setup["options"]["install_requires"]  # optional only
    makefile = (CONFIGS.parent / "Makefile").read_text()
    assert '.[notebook]' in makefile and "jupyter lab notebooks/" in makefile
    handbook = "\n".join(p.read_text() for p in [CONFIGS.parent / "README.md",
                                                  *(CONFIGS.parent / "docs").glob("*.md")])
    assert "make notebook" in handbook
