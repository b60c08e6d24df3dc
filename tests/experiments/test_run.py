import json
import re
from pathlib import Path

import pytest
from hydra.errors import MissingConfigException

import planners
from controllers import MissingCheckpoint, available
from experiments.runner import run

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
# Our named controllers; controller=external runs a policy given by _target_ (tested below).
CONTROLLER_CONFIGS = sorted(p.stem for p in (CONFIGS / "controller").glob("*.yaml")
                            if p.stem != "external")
PLANNER_CONFIGS = sorted(p.stem for p in (CONFIGS / "planner").glob("*.yaml"))
TINY = ["episodes=1", "max_steps=120", "progress=false"]
FAST_MODEL = "controller.n_commands=300"  # a coarse model, learnt in a second or two


def overrides_for(controller: str) -> list[str]:
    extra = [FAST_MODEL] if controller in ("knn", "pid", "mpc") else []
    return [f"controller={controller}", *extra, *TINY]


def check_outputs(out: Path, result: dict, episodes: int) -> None:
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["summary"] == json.loads(json.dumps(result["summary"]))
    assert len(metrics["episodes"]) == episodes
    for ep in metrics["episodes"]:
        for key in ("success", "time_to_goal_s", "path_length_m", "wall_hits", "replans",
                    "falls", "arrival_speed_mps", "reason"):
            assert key in ep
    assert (out / "trajectory.png").stat().st_size > 1000
    assert list((out / "tb").rglob("events.out.tfevents.*"))


def test_every_controller_config_is_known():
    assert set(CONTROLLER_CONFIGS) == set(available())


@pytest.mark.parametrize("controller", CONTROLLER_CONFIGS)
def test_runs_every_controller_behind_a_planner(compose_cfg, tmp_path, controller):
    cfg = compose_cfg(overrides=[*overrides_for(controller), "maze=rooms", "+planner=convex"])
    if controller == "ddpg" and not Path(cfg.controller.checkpoint).is_file():
        with pytest.raises(MissingCheckpoint, match="experiments.train task=local"):
            run(cfg, out_dir=tmp_path, verbose=False)
        return
    result = run(cfg, out_dir=tmp_path, verbose=False)
    check_outputs(tmp_path, result, 1)
    ep = result["episodes"][0]
    assert ep["waypoints"] > 2 and result["planner"]["name"] == "convex"
    assert ep["path_length_m"] > 0.01  # the ball moved in 1.2 s
    assert ep["success"] or ep["reason"] == "time limit"


@pytest.mark.parametrize("planner", PLANNER_CONFIGS)
def test_runs_every_planner_config(compose_cfg, tmp_path, planner):
    maze = "wooden_easy" if planner == "course" else "rooms"  # a layout with a course
    cfg = compose_cfg(overrides=[*overrides_for("mpc"), f"maze={maze}", f"+planner={planner}"])
    result = run(cfg, out_dir=tmp_path, verbose=False)
    check_outputs(tmp_path, result, 1)
    assert result["planner"]["name"] == planner and result["planner"]["nodes"] > 0


def test_default_run_reaches_the_goal_and_writes_a_video(compose_cfg, tmp_path, capsys):
    cfg = compose_cfg(overrides=["+planner=convex", "episodes=2", FAST_MODEL, "video=true",
                                 "video_size=64", "progress=false"])
    assert cfg.maze.name == "classic" and cfg.sim.ball == "steel"
    result = run(cfg, out_dir=tmp_path)
    check_outputs(tmp_path, result, 2)
    assert result["summary"]["success_rate"] == 1.0
    assert (tmp_path / "episode.mp4").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "success 100%" in printed and str(tmp_path / "trajectory.png") in printed


def test_flat_baseline_and_random_start_goal(compose_cfg, tmp_path):
    cfg = compose_cfg(overrides=[*overrides_for("mpc"), "maze=open", "episodes=2",
                                 "random_start_goal=true"])
    result = run(cfg, out_dir=tmp_path, verbose=False)
    starts = [tuple(e["start"]) for e in result["episodes"]]
    assert starts[0] != starts[1]
    assert result["planner"] is None
    assert all(e["waypoints"] == 2 for e in result["episodes"])  # straight at the goal


def test_unknown_controller_is_refused(compose_cfg, tmp_path):
    with pytest.raises(MissingConfigException, match="mpc"):  # Hydra lists the options
        compose_cfg(overrides=["controller=lqg"])
    cfg = compose_cfg(overrides=["controller.name=lqg", *TINY])
    with pytest.raises(ValueError, match="unknown controller 'lqg'; known: direction"):
        run(cfg, out_dir=tmp_path, verbose=False)


def test_unknown_planner_is_refused(compose_cfg, tmp_path):
    cfg = compose_cfg(overrides=["+planner=convex", "planner.name=dfs", "controller=direction",
                                 *TINY])
    with pytest.raises(ValueError, match="unknown planner 'dfs'") as err:
        run(cfg, out_dir=tmp_path, verbose=False)
    for name in planners.available():
        assert name in str(err.value)


def test_unreachable_goal_is_a_failed_episode_and_the_run_goes_on(compose_cfg, tmp_path):
    layout = tmp_path / "split.txt"
    layout.write_text("#########\n#S..#...#\n#...#..G#\n#########\n")
    cfg = compose_cfg(overrides=["maze=file", f"maze.path={layout}", "+planner=astar",
                                 "controller=direction", "episodes=2", *TINY[1:]])
    out = tmp_path / "out"
    result = run(cfg, out_dir=out, verbose=False)
    check_outputs(out, result, 2)
    for ep in result["episodes"]:
        assert not ep["success"] and ep["reason"].startswith("no plan")
    assert result["summary"]["success_rate"] == 0.0


@pytest.mark.parametrize(("override", "named"), [
    ("episodes=0", "episodes: must be an integer >= 1, got 0"),
    ("episodes=-1", "episodes: must be an integer >= 1, got -1"),
    ("seed=abc", "seed: must be an integer >= 0, got 'abc'"),
    ("maze=file", "maze=file needs maze.path=<file>"),
    ("goal_tolerance=nan", "goal_tolerance: must be a finite number > 0.0, got nan"),
    ("video_size=-5", "video_size: must be an integer in [16, 4096], got -5"),
    ("video_size=0", "video_size"),
    ("max_steps=0", "max_steps"),
    ("controller=external", "controller._target_: needs a value"),
    ("follow.radius=-1", "follow.radius"),
    ("+planner=convex planner.clearance=-1", "planner.clearance: must be a finite number > 0"),
])
def test_bad_options_fail_before_set_up_and_leave_no_metrics(compose_cfg, tmp_path, override,
                                                              named):
    from experiments.config import ConfigError

    cfg = compose_cfg(overrides=[*TINY, *override.split()])
    with pytest.raises(ConfigError) as err:
        run(cfg, out_dir=tmp_path / "out", verbose=False)
    assert named in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()  # no metrics.json: the report lists it as failed


def test_an_external_policy_runs_behind_a_planner(compose_cfg, tmp_path):
    cfg = compose_cfg(overrides=["controller=external",
                                 "controller._target_=tests.experiments.policies.SteerPolicy",
                                 "+controller.gain=12.0", "+planner=convex", "maze=rooms",
                                 "episodes=1", "max_steps=1500", "progress=false"])
    result = run(cfg, out_dir=tmp_path, verbose=False)
    check_outputs(tmp_path, result, 1)
    ep = result["episodes"][0]
    assert result["controller"] == "external" and ep["waypoints"] > 2
    assert ep["success"], ep["reason"]


@pytest.mark.parametrize(("target", "named"), [
    ("tests.experiments.policies.Nowhere", "controller._target_=tests.experiments.policies."
                                           "Nowhere: cannot import it"),
    ("tests.experiments.policies.NoAct", "the policy has no act() method"),
])
def test_a_bad_external_policy_is_named(compose_cfg, tmp_path, target, named):
    from experiments.config import ConfigError

    cfg = compose_cfg(overrides=["controller=external", f"controller._target_={target}", *TINY])
    with pytest.raises(ConfigError, match=re.escape(named)):
        run(cfg, out_dir=tmp_path, verbose=False)


def test_failure_reasons_print_plain_numbers(compose_cfg, tmp_path):
    layout = tmp_path / "split.txt"
    layout.write_text("#########\n#S..#...#\n#...#..G#\n#########\n")
    cfg = compose_cfg(overrides=["maze=file", f"maze.path={layout}", "+planner=astar",
                                 "controller=direction", *TINY])
    run(cfg, out_dir=tmp_path / "out", verbose=False)
    text = (tmp_path / "out" / "metrics.json").read_text()
    assert "no plan: goal (0.06, -0.01) lies in another free region" in text
    assert "np.float" not in text


def test_a_board_file_runs_from_its_course_and_prints_its_repairs(compose_cfg, tmp_path, capsys):
    board = tmp_path / "board.yaml"  # no start, no goal; segment 1 runs through the 2nd wall
    board.write_text("units: mm\nsize: [276, 231]\nwalls:\n  - [-100, -50, -95.5, 115.5]\n"
                     "  - [20, -115.5, 24.5, 40]\ncourse:\n  - [-120, -100]\n  - [0, -100]\n"
                     "  - [120, 100]\n")
    cfg = compose_cfg(overrides=["maze=file", f"maze.path={board}", "+planner=course",
                                 "controller=direction", *TINY])
    result = run(cfg, out_dir=tmp_path / "out")
    out = capsys.readouterr().out
    assert "course segment 1 (1 -> 2) repaired: segment 1 (1 -> 2) runs through walls[1]" in out
    (rep,) = result["planner"]["stats"]["repairs"]
    assert rep["segment"] == 1 and rep["obstacles"] == ["walls[1]"]
    ep = result["episodes"][0]
    assert abs(ep["start"][0] + 0.12) < 3e-3 and abs(ep["start"][1] + 0.1) < 3e-3  # course ends
    assert abs(ep["goal"][0] - 0.12) < 1e-9 and abs(ep["goal"][1] - 0.1) < 1e-9
    assert ep["course_waypoints"] == 3


# ---------------------------------------------------------------------------- results on disk
QUICK = ["controller=direction", "maze=open", "episodes=1", "max_steps=30", "progress=false"]


@pytest.mark.parametrize("fault", ["enospc@2", "enospc@6", "enospc@10", "enospc@1+"],
                         ids=["picture", "timings", "metrics", "disk stays full"])
def test_a_full_disk_leaves_a_failed_run_that_no_report_counts(compose_cfg, tmp_path, fault):
    """The write points of a run: trajectory.png (1-4), timings.json (5-8), metrics.json
    (9-12), each begin / torn / written / replaced (maze.files); ENOSPC half-way through one."""
    from experiments import results
    from maze.files import inject

    out = tmp_path / "run"
    with inject(fault), pytest.raises(OSError, match="No space left"):
        run(compose_cfg(overrides=QUICK), out_dir=out, verbose=False)
    assert not (out / "metrics.json").exists() and not (out / "trajectory.png").exists()
    assert not list(out.glob(".*.tmp*"))  # no temporary file left behind
    error = out / "error.txt"
    if fault.endswith("+"):
        assert not error.exists()  # nothing could be written; the report still counts no result
    else:
        assert error.read_text().startswith("OSError: [Errno 28] No space left on device")
    if fault.endswith("+"):  # nothing of the run on disk (outside Hydra): no run to count
        with pytest.raises(results.NoRuns):
            results.collect([tmp_path])
        return
    runs, episodes = results.collect([tmp_path])
    assert list(runs["status"]) == ["failed"] and "No space left" in runs["error"][0]
    assert episodes.empty


def test_metrics_hold_results_and_solver_counts_and_timings_go_apart(compose_cfg, tmp_path):
    result = run(compose_cfg(overrides=[*QUICK, "+planner=convex"]), out_dir=tmp_path,
                 verbose=False)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    timings = json.loads((tmp_path / "timings.json").read_text())
    assert metrics == json.loads(json.dumps(result))
    text = json.dumps(metrics)
    assert "_time_s" not in text and "build_s" not in text and "setup_s" not in text
    assert timings["planner_build_s"] > 0 and timings["controller_setup_s"] >= 0
    assert "build_time_s" in timings["planner_stats"]


@pytest.mark.slow
def test_the_same_seed_gives_bitwise_the_same_metrics_alone_and_on_a_busy_machine(tmp_path):
    """cmpc's solver stops after a number of iterations, not a time: two CPU-bound processes
    beside the run change nothing in metrics.json (its fallbacks to LQR are counted there)."""
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[2]
    cmd = [sys.executable, "-m", "experiments.run", "controller=cmpc", "maze=wooden_easy",
           "+planner=convex", "episodes=1", "max_steps=200", "progress=false", "seed=0",
           "controller.n_commands=300"]

    def once(name: str) -> bytes:
        out = tmp_path / name
        proc = subprocess.run([*cmd, f"hydra.run.dir={out}"], cwd=repo, capture_output=True,
                              text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        return (out / "metrics.json").read_bytes()

    alone = once("alone")
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        busy = once("busy")
    finally:
        for p in burners:
            p.kill()
            p.wait()
    assert busy == alone
    stats = json.loads(alone)["controller_stats"]
    assert stats["solves"] > 0 and stats["fallbacks"] >= 0
