import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.errors import ConfigCompositionException

from experiments.config import ConfigError
from experiments.training import MultiLayoutEnv, build_env, export_policy, run_training
from rl import DDPG
from tests.experiments.helpers import assert_same_actor

ROOT = Path(__file__).resolve().parents[2]
# A tiny budget on two small layouts: one epoch of one cycle of one episode.
TINY = [
    "task=local", "task.layouts=[open,classic]", "task.generated=[]",
    "task.budget.n_epochs=1", "task.budget.n_cycles=1", "task.budget.n_episodes_per_cycle=1",
    "task.budget.n_batches=2", "task.budget.n_eval_episodes=2", "final_eval_episodes=2",
    "rl.agent.hidden_sizes=[32,32]", "rl.replay.capacity=8", "rl.schedule.batch_size=16",
    "progress=false",
]


def scalar_tags(tb_dir: Path) -> set[str]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for path in tb_dir.rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(path))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    return tags


def test_tiny_run_writes_events_checkpoints_and_result(compose_cfg, tmp_path):
    cfg = compose_cfg("train", TINY)
    info = run_training(cfg, tmp_path, command="test")
    assert {"eval/success_rate", "charts/episode_length", "charts/episodes_per_epoch",
            "charts/SPS", "losses/actor", "losses/critic"} <= scalar_tags(tmp_path / "tb")
    for name in ("last.pt", "best.pt", "replay-000001.npz"):
        assert (tmp_path / "checkpoints" / name).is_file()
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["total_episodes"] == 1 == len(saved["success_per_epoch"])
    assert saved["total_agent_steps"] == info["total_agent_steps"] > 0
    assert saved["final_evaluation"]["episodes"] == 2
    assert saved["agent"]["hidden_sizes"] == [32, 32]


def test_resume_continues_as_an_uninterrupted_run(compose_cfg, tmp_path):
    two = [*TINY, "task.budget.n_epochs=2"]
    straight = run_training(compose_cfg("train", two), tmp_path / "straight")
    run_training(compose_cfg("train", TINY), tmp_path / "killed")
    last = tmp_path / "killed" / "checkpoints" / "last.pt"
    resumed = run_training(compose_cfg("train", [*two, f"resume={last}"]), tmp_path / "resumed")
    assert resumed["total_episodes"] == 2 == straight["total_episodes"]
    assert resumed["total_agent_steps"] == straight["total_agent_steps"]
    assert resumed["success_per_epoch"] == straight["success_per_epoch"]
    assert_same_actor(tmp_path / "straight" / "checkpoints" / "last.pt",
                      tmp_path / "resumed" / "checkpoints" / "last.pt")


def test_unknown_option_is_refused_by_hydra(compose_cfg):
    with pytest.raises(ConfigCompositionException, match="n_epoch"):
        compose_cfg("train", ["task.budget.n_epoch=3"])


def test_added_unknown_option_is_refused_before_training(compose_cfg, tmp_path):
    cfg = compose_cfg("train", [*TINY, "+rl.agent.learning_rate=0.1"])
    with pytest.raises(ConfigError, match="learning_rate.*known: action_l2"):
        run_training(cfg, tmp_path)
    assert not (tmp_path / "tb").exists()


def test_command_line_refuses_an_unknown_option():
    proc = subprocess.run([sys.executable, "-m", "experiments.train", "task=local", "epochs=3"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    assert "Could not override 'epochs'" in proc.stderr


def test_every_task_and_rl_option_composes_and_builds_its_env(compose_cfg):
    for task in sorted(p.stem for p in (ROOT / "configs" / "task").glob("*.yaml")):
        for rl in sorted(p.stem for p in (ROOT / "configs" / "rl").glob("*.yaml")):
            cfg = compose_cfg("train", [f"task={task}", f"rl={rl}"])
            assert cfg.rl.replay.strategy in ("future", "next", "final", "none")
        train_env, eval_env = build_env(cfg.task), build_env(cfg.task, evaluation=True)
        try:
            layout = train_env.unwrapped.obs_layout
            assert train_env.observation_space["observation"].shape == (layout.size,)
            assert layout.size >= 16
            hops = cfg.task.get("chain_hops") or 1
            assert train_env.unwrapped.max_steps == cfg.task.max_episode_steps * hops
            # (a tracking episode follows its whole stretch in the evaluation too)
            assert eval_env.unwrapped.max_steps == cfg.task.max_episode_steps * (
                hops if cfg.task.get("tracking") else 1)
        finally:
            train_env.close()
            eval_env.close()


def test_reference_rl_config_uses_next_with_k_1(compose_cfg):
    cfg = compose_cfg("train", ["rl=ddpg_reference"])
    assert (cfg.rl.replay.strategy, cfg.rl.replay.k) == ("next", 1)
    assert cfg.rl.agent.action_l2 == compose_cfg("train", []).rl.agent.action_l2


def test_info_dependent_rewards_are_refused(compose_cfg):
    cfg = compose_cfg("train", [*TINY, "+task.env.collision_penalty=0.1"])
    with pytest.raises(ConfigError, match="collision_penalty"):
        build_env(cfg.task)


def test_multi_layout_env_is_seeded_and_visits_every_layout(compose_cfg):
    cfg = compose_cfg("train", TINY)
    sequences = []
    for _ in range(2):
        env = build_env(cfg.task)
        assert isinstance(env.unwrapped, MultiLayoutEnv)
        env.reset(seed=3)
        seq = [(env.unwrapped.index, tuple(env.reset()[0]["desired_goal"])) for _ in range(12)]
        env.close()
        sequences.append(seq)
    assert sequences[0] == sequences[1]
    assert {i for i, _ in sequences[0]} == {0, 1}


def test_export_is_smaller_and_acts_like_the_best_checkpoint(compose_cfg, tmp_path):
    cfg = compose_cfg("train", TINY)
    info = run_training(cfg, tmp_path / "run")
    best = tmp_path / "run" / "checkpoints" / "best.pt"
    out = export_policy(best, tmp_path / "policy.pt", info)
    assert out.stat().st_size < 0.6 * best.stat().st_size
    assert json.loads(out.with_suffix(".json").read_text())["task"] == "local"
    a, b = DDPG.from_checkpoint(best), DDPG.from_checkpoint(out)
    obs = np.random.default_rng(0).normal(0, 0.05, size=(5, 16)).astype(np.float32)
    goal = np.random.default_rng(1).normal(0, 0.05, size=(5, 2)).astype(np.float32)
    np.testing.assert_array_equal(a.act(obs, goal, deterministic=True),
                                  b.act(obs, goal, deterministic=True))


def test_chained_hops_give_new_goals_to_a_moving_ball():
    from maze.env import LabyrinthLocalEnv
    from maze.wrappers import ChainedHops

    env = ChainedHops(LabyrinthLocalEnv("open", max_steps=300), hops=3, hop_steps=100)
    finished = []  # episodes whose three hops all succeeded: a crude PD controller fails some
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        goals, speeds_at_switch, terminated, truncated = [obs["desired_goal"].copy()], [], False, \
            False
        while not (terminated or truncated):
            p, pp = obs["observation"][6:8], obs["observation"][4:6]
            action = np.clip(20.0 * (obs["desired_goal"] - p) - 0.1 * (p - pp) / 0.01, -1, 1)
            obs, reward, terminated, truncated, info = env.step(action)
            if not np.array_equal(obs["desired_goal"], goals[-1]):
                goals.append(obs["desired_goal"].copy())
                speeds_at_switch.append(info["speed"])
                assert reward == 0.0 and info["is_success"] and not terminated  # goes on
            else:
                assert reward == (0.0 if info["is_success"] else -1.0)
                assert np.isclose(info["distance"],
                                  np.linalg.norm(obs["achieved_goal"] - goals[-1]), atol=1e-6)
        assert len(goals) <= 3
        if terminated and info["is_success"]:
            assert len(goals) == 3  # success ends the episode only at the last hop
            finished.append((goals, speeds_at_switch))
    env.close()
    assert len(finished) >= 2
    for goals, speeds_at_switch in finished:
        for a, b in zip(goals, goals[1:], strict=False):
            assert 0.02 - 0.011 <= np.linalg.norm(b - a) <= 0.08 + 0.011  # a hop from the ball
        assert min(speeds_at_switch) > 0.02  # the next hop starts from a moving ball


def test_chained_hop_times_out_after_its_own_step_limit():
    from maze.env import LabyrinthLocalEnv
    from maze.wrappers import ChainedHops

    env = ChainedHops(LabyrinthLocalEnv("open", max_steps=300), hops=3, hop_steps=40)
    env.reset(seed=0)
    for t in range(40):
        *_, terminated, truncated, _ = env.step(np.zeros(2))  # the ball stays at rest
        assert truncated == (t == 39) and not terminated
    env.close()


def test_a_resume_without_a_new_best_keeps_the_best_final_evaluation_and_export(compose_cfg,
                                                                                 tmp_path):
    # Seed 3: 50 % after the first epoch, and the later two epochs do not beat it.
    run_training(compose_cfg("train", [*TINY, "seed=3"]), tmp_path / "killed")
    last = tmp_path / "killed" / "checkpoints" / "last.pt"
    export = tmp_path / "policy.pt"
    resumed = run_training(compose_cfg("train", [*TINY, "seed=3", "task.budget.n_epochs=3",
                                                 f"resume={last}", f"export={export}"]),
                           tmp_path / "resumed")
    rates = [e["success_rate"] for e in resumed["success_per_epoch"]]
    assert len(rates) == 3 and max(rates[1:]) <= rates[0]  # no later epoch beats the first
    best = tmp_path / "resumed" / "checkpoints" / "best.pt"
    assert best.is_file()
    assert DDPG.read_checkpoint(best)["extra"]["best_success"] == rates[0]
    assert resumed["final_evaluation"]["episodes"] == 2 and resumed["budget_spent"] is None
    assert resumed["epochs_trained"] == 2
    assert export.is_file() and export.with_suffix(".json").is_file()
    # the earlier best, carried over
    assert_same_actor(tmp_path / "killed" / "checkpoints" / "best.pt", best)


def test_a_resume_with_its_budget_spent_says_so_and_still_evaluates(compose_cfg, tmp_path,
                                                                    caplog):
    run_training(compose_cfg("train", TINY), tmp_path / "done")
    last = tmp_path / "done" / "checkpoints" / "last.pt"
    export = tmp_path / "policy.pt"
    with caplog.at_level("WARNING"):
        info = run_training(compose_cfg("train", [*TINY, f"resume={last}", f"export={export}"]),
                            tmp_path / "again")
    assert "already reach the budget of 1 epochs" in info["budget_spent"]
    assert any("nothing left to train" in r.getMessage() for r in caplog.records)
    saved = json.loads((tmp_path / "again" / "result.json").read_text())
    assert saved["budget_spent"] == info["budget_spent"] and saved["epochs_trained"] == 0
    assert saved["final_evaluation"]["episodes"] == 2
    assert (tmp_path / "again" / "checkpoints" / "best.pt").is_file() and export.is_file()


def test_a_resume_whose_best_checkpoint_is_gone_is_refused(compose_cfg, tmp_path):
    from rl import CheckpointError

    # A run whose best epoch is not its last (the first seed that gives one).
    for seed in range(8):
        run_training(compose_cfg("train", [*TINY, "task.budget.n_epochs=3", f"seed={seed}"]),
                     tmp_path / f"run{seed}")
        ckpt = tmp_path / f"run{seed}" / "checkpoints"
        history = DDPG.read_checkpoint(ckpt / "last.pt")["extra"]["success_history"]
        if history[-1] < max(history):
            break
    assert history[-1] < max(history)
    (ckpt / "best.pt").unlink()
    with pytest.raises(CheckpointError, match="best.pt.*is missing"):
        run_training(compose_cfg("train", [*TINY, "task.budget.n_epochs=4", f"seed={seed}",
                                           f"resume={ckpt / 'last.pt'}"]), tmp_path / "r")


@pytest.mark.parametrize(("override", "named"), [
    ("seed=abc", "seed: must be an integer"),
    ("task.budget.n_epochs=0", "task.budget.n_epochs: must be an integer >= 1, got 0"),
    ("final_eval_episodes=-1", "final_eval_episodes"),
    ("num_threads=0", "num_threads"),
    ("progress=maybe", "progress: must be true or false"),
    ("rl.agent.gamma=abc", "rl.agent.gamma: must be a finite number"),
    ("rl.agent.hidden_sizes=[0,8]", "rl.agent.hidden_sizes"),
    ("resume=/no/such/last.pt", "resume: no checkpoint at /no/such/last.pt"),
    ("export=policy.txt", "export: must be a .pt file"),
    ("seed=-1", "seed: must be an integer >= 0, got -1"),
])
def test_bad_training_options_are_named_before_anything_is_built(compose_cfg, tmp_path,
                                                                  override, named):
    with pytest.raises(ConfigError, match=re.escape(named)):
        run_training(compose_cfg("train", [*TINY, override]), tmp_path)
    assert not (tmp_path / "tb").exists()


def test_the_wrappers_and_export_are_library_code_reexported_here():
    import experiments.train as entry
    import experiments.training as library
    import maze.wrappers
    import rl

    for name in entry.__all__:  # the command re-exports its library: old imports keep working
        if name != "main":
            assert getattr(entry, name) is getattr(library, name), name
    assert entry.MultiLayoutEnv is maze.wrappers.MultiLayoutEnv
    assert entry.ActionRepeat is maze.wrappers.ActionRepeat
    assert entry.ChainedHops is maze.wrappers.ChainedHops
    assert entry.export_policy is rl.export_policy
    assert entry.final_evaluation is rl.final_evaluation


# ---------------------------------------------------------------------------- velocity goals
# The velocity-goal task on two small layouts (a 2 cm grid and a metric board with holes), two
# envs stepped together: one epoch of two cycles of two episodes.
TINY_VEL = [
    "task=local_vel", "rl=ddpg_vel", "task.layouts=[open]", "task.generated=[]",
    "task.lattices=[]", "task.boards=[{seed: 1000, count: 1, size: [0.2, 0.2]}]",
    "task.n_envs=2", "task.budget.n_epochs=1", "task.budget.n_cycles=2",
    "task.budget.n_episodes_per_cycle=2", "task.budget.n_batches=2",
    "task.budget.n_eval_episodes=2", "final_eval_episodes=2", "rl.agent.hidden_sizes=[32,32]",
    "rl.replay.capacity=16", "rl.schedule.batch_size=16", "progress=false",
]


def test_velocity_task_trains_on_a_vector_env_and_exports(compose_cfg, tmp_path):
    export = tmp_path / "vel.pt"
    info = run_training(compose_cfg("train", [*TINY_VEL, f"export={export}"]), tmp_path / "run")
    assert info["agent"]["goal_dim"] == 4 and info["agent"]["features"] == "relative"
    assert info["total_episodes"] >= 4
    agent = DDPG.from_checkpoint(export)
    assert (agent.goal_dim, agent.features) == (4, "relative")
    assert DDPG.read_checkpoint(export)["extra"]["action_repeat"] == 5


def test_velocity_task_resume_continues_exactly_with_a_vector_env(compose_cfg, tmp_path):
    two = [*TINY_VEL, "task.budget.n_epochs=2", "final_eval_episodes=0"]
    straight = run_training(compose_cfg("train", two), tmp_path / "straight")
    run_training(compose_cfg("train", [*TINY_VEL, "final_eval_episodes=0"]), tmp_path / "cut")
    last = tmp_path / "cut" / "checkpoints" / "last.pt"
    resumed = run_training(compose_cfg("train", [*two, f"resume={last}"]), tmp_path / "resumed")
    assert resumed["total_agent_steps"] == straight["total_agent_steps"]
    assert resumed["success_per_epoch"] == straight["success_per_epoch"]
    a = DDPG.from_checkpoint(tmp_path / "straight" / "checkpoints" / "last.pt")
    b = DDPG.from_checkpoint(tmp_path / "resumed" / "checkpoints" / "last.pt")
    for key, value in a.actor.state_dict().items():
        assert torch.equal(value, b.actor.state_dict()[key])


def test_training_layouts_cover_cell_sizes_corridors_and_boards_but_not_the_suite(compose_cfg):
    from experiments.training import build_layouts
    from maze import suite

    layouts = build_layouts(compose_cfg("train", ["task=local_vel"]).task)
    cells = {m.cell_size for m in layouts if not m.is_board}
    assert {0.002, 0.003, 0.004, 0.008, 0.015, 0.02} <= cells
    assert sum(m.is_board and len(m.geometry.holes) > 0 for m in layouts) >= 3
    suite_walls = {m.name: m for m in suite.layouts(None, quick=True)}
    for m in layouts:  # none is a suite layout (same walls and holes)
        for s in suite_walls.values():
            same = (m.size_m == s.size_m and np.array_equal(m.geometry.walls, s.geometry.walls))
            assert not same, f"{m.name} is the suite's {s.name}"


def test_ablation_sweep_has_36_points_and_its_report_fills_the_readme(compose_cfg, tmp_path):
    from experiments.report_training import END, START, ablation_rows, ablation_table, main

    cfg = compose_cfg("train", ["+sweep=ablations"])
    assert cfg.task.name == "local_vel" and cfg.rl.agent.features == "relative"
    from hydra import compose

    full = compose(config_name="train", overrides=["+sweep=ablations"], return_hydra_config=True)
    params = full.hydra.sweeper.params
    assert int(np.prod([len(str(v).split(",")) for v in params.values()])) == 36
    for i, (strategy, seed) in enumerate([("future", 0), ("future", 1), ("none", 0)]):
        run_training(compose_cfg("train", [*TINY_VEL, f"rl.replay.strategy={strategy}",
                                           f"seed={seed}", "final_eval_episodes=0"]),
                     tmp_path / "sweep" / str(i))
    rows = ablation_rows(tmp_path / "sweep")
    assert [(r["strategy"], sorted(r["seeds"])) for r in rows] == [("future", [0, 1]),
                                                                   ("none", [0])]
    table = ablation_table(rows)
    assert table.count("\n") == 3 and "| future | 5 | on |" in table
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{START}\nold table\n{END}\nrest\n")
    assert main(["--ablations", str(tmp_path / "sweep"), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "old table" not in text and table in text and text.endswith(f"{END}\nrest\n")


def test_bench_rl_names_the_extra_when_sb3_is_missing(monkeypatch):
    from experiments import bench_rl

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # an uninstalled package
    with pytest.raises(ImportError, match=r"pip install -e \.\[bench\]"):
        bench_rl.main(["--peer", "sb3"])


# The SB3 side by side on a tiny budget: two epochs of two episodes on one open layout.
PEER_TINY = [
    "task=local", "task.layouts=[open]", "task.generated=[]", "task.budget.n_epochs=2",
    "task.budget.n_cycles=1", "task.budget.n_episodes_per_cycle=2", "task.budget.n_batches=2",
    "task.budget.n_eval_episodes=2", "rl.agent.hidden_sizes=[32,32]",
    "rl.schedule.batch_size=16", "progress=false",
]


def _peer_table(out: str) -> dict[str, list[str]]:
    """The rows of the side by side's final table: algorithm -> the cells after its name."""
    lines = out.splitlines()
    head = next(i for i, line in enumerate(lines)
                if line.startswith("algorithm") and "train CPU s" in line)
    names = ("ours (DDPG+HER)", "SB3 DDPG+HER", "SB3 TD3+HER")
    return {name: line[len(name):].split() for line in lines[head + 1:head + 4]
            for name in names if line.startswith(name)}


@pytest.fixture
def torch_threads():
    """Restores torch's thread count after a benchmark set it."""
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def test_sb3_wall_budget_stops_at_the_first_step_past_it(compose_cfg, torch_threads):
    pytest.importorskip("stable_baselines3")
    from experiments import bench_rl

    cfg = compose_cfg("train", PEER_TINY)
    budget = 1.0
    run = bench_rl.train_sb3("TD3", cfg, total_steps=1000, every=None, n_eval=2,
                             wall_budget=budget, marks=[0.3, budget])
    assert run.stop == "wall budget"
    # stopped at the first step whose training wall time reached the budget, not later
    assert run.wall_before_stop < budget <= run.wall_s
    assert run.agent_steps < bench_rl.WALL_STEP_CAP * 1000
    # evaluated at the mark below the budget and once at the stopping step
    (wall0, steps0, _), (wall1, steps1, _) = run.history
    assert 0.3 <= wall0 < budget and steps0 < steps1 == run.agent_steps and wall1 == run.wall_s
    assert run.cpu_s > 0


def test_sb3_wall_budget_is_bounded_in_agent_steps(compose_cfg, torch_threads, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from experiments import bench_rl

    monkeypatch.setattr(bench_rl, "WALL_STEP_CAP", 2)
    run = bench_rl.train_sb3("DDPG", compose_cfg("train", PEER_TINY), total_steps=60,
                             every=None, n_eval=2, wall_budget=1e6)
    assert run.stop == "step cap" and run.agent_steps == 120
    assert [h[1] for h in run.history] == [120]  # evaluated once, at its end


def test_sb3_step_budget_gives_each_algorithm_ours_agent_steps(torch_threads, capsys):
    pytest.importorskip("stable_baselines3")
    from experiments import bench_rl

    assert bench_rl.main(["--peer", "sb3", *PEER_TINY]) == 0
    out = capsys.readouterr().out
    total = int(re.search(r"budget (\d+) agent steps each", out).group(1))
    rows = _peer_table(out)
    assert set(rows) == {"ours (DDPG+HER)", "SB3 DDPG+HER", "SB3 TD3+HER"}
    assert all(int(cells[-1]) == total for cells in rows.values())
    assert "best final success" not in out and "not reproducible" not in out


def test_sb3_wall_budget_run_prints_steps_cpu_load_and_the_best_within_it(torch_threads,
                                                                          capsys):
    pytest.importorskip("stable_baselines3")
    from experiments import bench_rl

    assert bench_rl.main(["--peer", "sb3", "--peer-budget", "wall", *PEER_TINY]) == 0
    out = capsys.readouterr().out
    budget = float(re.search(r"budget ([\d.]+) s of training wall time each", out).group(1))
    assert "not reproducible" in out and "load (1 / 5 / 15 min)" in out
    rows = _peer_table(out)
    for name in ("SB3 DDPG+HER", "SB3 TD3+HER"):
        assert float(rows[name][-3]) >= budget  # its training wall s reached ours'
        assert f"{name}: stopped by the wall budget after {rows[name][-1]} agent steps" in out
    assert re.search(r"^(PASS|MISS)  ours", out, re.M)
    assert re.search(r"^best final success within the same [\d.]+ s of training wall time: ",
                     out, re.M)


def test_wall_budget_without_the_sb3_peer_is_refused(capsys):
    from experiments import bench_rl

    with pytest.raises(SystemExit) as exc:
        bench_rl.main(["--peer-budget", "wall", "task=local"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "--peer-budget wall" in err and "needs --peer sb3" in err


def test_an_export_into_a_folder_that_cannot_be_written_fails_before_training(compose_cfg,
                                                                             tmp_path):
    (tmp_path / "a-file").write_text("x")
    target = tmp_path / "a-file" / "policy.pt"  # a folder that cannot be made
    with pytest.raises(ConfigError, match=re.escape(f"export={target}: cannot write into")):
        run_training(compose_cfg("train", [*TINY, f"export={target}"]), tmp_path / "run")
    assert not (tmp_path / "run" / "tb").exists()


def test_export_without_a_final_evaluation_is_written_and_says_so(compose_cfg, tmp_path, caplog):
    export = tmp_path / "policy.pt"
    with caplog.at_level("INFO"):
        info = run_training(compose_cfg("train", [*TINY, "final_eval_episodes=0",
                                                  f"export={export}"]), tmp_path / "run")
    assert export.is_file() and info["exported_to"] == str(export)
    assert info["final_evaluation"] is None
    assert any("final_eval_episodes=0" in r.getMessage() for r in caplog.records)
    assert json.loads(export.with_suffix(".json").read_text())["final_evaluation"] is None


@pytest.mark.slow
def test_more_envs_than_memory_allows_are_refused_with_the_estimate(tmp_path):
    """Under an address-space limit the trainer refuses before building the envs (PyBullet
    would abort the process without a Python exception)."""
    import resource

    def limit():  # 3 GB of address space: imports and one env fit, 30 envs do not
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "experiments.train", "task=local",
                           "task.generated=[]", "+task.n_envs=30", "progress=false",
                           f"hydra.run.dir={out}"], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, preexec_fn=limit)
    assert proc.returncode == 1, proc.stderr[-2000:]  # an exception, not a signal
    message = re.search(r"task.n_envs=30: the training needs about ([\d.]+) GB of address "
                        r"space \(30 envs of about \d+ MB each.*RLIMIT_AS.*leaves ([\d.]+) GB",
                        proc.stderr)
    assert message, proc.stderr[-2000:]
    assert float(message.group(1)) > float(message.group(2))
    assert "task.n_envs=30" in (out / "error.txt").read_text()
    assert not (out / "result.json").exists()


TINY_TRACK = [
    "task=track", "rl=ddpg_demo", "task.layouts=[open]", "task.lattices=[]",
    "task.boards=[{seed: 2000, count: 1, size: [0.276, 0.231], holes: [35, 50]}]",
    "task.n_envs=2", "task.budget.n_epochs=1", "task.budget.n_cycles=1",
    "task.budget.n_episodes_per_cycle=2", "task.budget.n_batches=2",
    "task.budget.n_eval_episodes=2", "final_eval_episodes=0", "task.demos.episodes=2",
    "rl.agent.hidden_sizes=[16,16]", "rl.replay.capacity=8", "rl.schedule.batch_size=16",
    "rl.schedule.demo_batch_size=8", "progress=false",
    "+task.demos.teacher_params.n_commands=100",  # a quick identification of the teacher
]


@pytest.mark.slow
def test_track_task_collects_demonstrations_once_and_refuses_a_file_of_another_layout(
        compose_cfg, tmp_path):
    demos = tmp_path / "demos.npz"
    info = run_training(compose_cfg("train", [*TINY_TRACK, f"task.demos.file={demos}"]),
                        tmp_path / "a")
    assert info["demos"]["collected"] and info["demos"]["episodes"] == 2 and demos.is_file()
    assert info["agent"]["bc_weight"] == 10.0
    names = [n for n, _ in info["agent"]["obs_layout"]["extras"]]
    assert names == ["wall_rays(50mm)", "hole_rays(50mm)"]
    again = run_training(compose_cfg("train", [*TINY_TRACK, f"task.demos.file={demos}"]),
                         tmp_path / "b")
    assert not again["demos"]["collected"]  # read, not collected again
    assert again["demos"]["transitions"] == info["demos"]["transitions"]
    from rl.demos import DemoError

    with pytest.raises(DemoError, match=rf"{demos} was recorded with another observation"):
        run_training(compose_cfg("train", [*TINY_TRACK, f"task.demos.file={demos}",
                                           "task.env.sensing.rays=8"]), tmp_path / "c")
