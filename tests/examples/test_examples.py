"""The scripts of examples/ run as a researcher runs them, on tiny budgets."""

from __future__ import annotations

import ast
import io
import runpy
import sys
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

pytestmark = pytest.mark.slow


def run(name: str, *args: str) -> str:
    """Runs ``examples/<name>`` with ``args`` in this process; returns what it printed."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small nets: one thread is the fastest, and the machine is shared
    old = sys.argv
    sys.argv = [str(EXAMPLES / name), *args]
    out = io.StringIO()
    try:
        with redirect_stdout(out):
            runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    finally:
        sys.argv = old
        torch.set_num_threads(threads)
    return out.getvalue()


def user_lines(path: Path) -> int:
    """Lines of code in a script: not blank, not comments, not the docstring."""
    tree = ast.parse(path.read_text())
    doc = tree.body[0] if isinstance(tree.body[0], ast.Expr) else None
    skip = set(range(doc.lineno, doc.end_lineno + 1)) if doc else set()
    return sum(1 for i, line in enumerate(path.read_text().splitlines(), start=1)
               if line.strip() and not line.strip().startswith("#") and i not in skip)


@pytest.fixture(scope="module")
def sb3_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("sb3") / "td3_her_local.zip"
    printed = run("train_sb3_her.py", "--steps", "200", "--out", str(path))
    return path, printed


def test_sb3_td3_her_trains_on_the_local_task_in_under_20_lines(sb3_model):
    import gymnasium as gym
    import torch
    from stable_baselines3 import TD3

    import maze  # noqa: F401

    path, printed = sb3_model
    assert user_lines(EXAMPLES / "train_sb3_her.py") < 20
    assert "trained 200 steps" in printed
    env = gym.make("LabyrinthLocal-v0", maze="classic")
    model = TD3.load(path, env=env)
    assert model.num_timesteps == 200
    fresh = TD3("MultiInputPolicy", env, seed=0)
    trained = dict(model.policy.actor.named_parameters())
    moved = [not torch.equal(p, trained[n]) for n, p in fresh.policy.actor.named_parameters()]
    assert any(moved)  # gradient steps happened after learning_starts
    env.close()


def test_sb3_policy_drives_behind_the_plan_follower(sb3_model):
    path, _ = sb3_model
    printed = run("sb3_behind_planner.py", "--model", str(path), "--steps", "200")
    line = printed.strip().splitlines()[-1]
    assert line.startswith("classic: success")
    waypoints = int(line.split("), ")[1].split()[0])
    assert waypoints >= 3  # it followed a convex plan, not a straight line
    assert "200 steps" in line


def test_our_ddpg_trains_and_is_scored_behind_a_plan(tmp_path):
    printed = run("train_ddpg.py", "--epochs", "1", "--cycles", "2", "--seeds", "1",
                  "--out", str(tmp_path))
    assert "trained 4 episodes" in printed
    assert (tmp_path / "checkpoints" / "best.pt").is_file()
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))
    assert "behind convex on classic: success" in printed


def test_any_policy_is_scored_on_a_family_with_intervals():
    printed = run("evaluate_policy.py", "--family", "rooms", "--seeds", "2", "--quick",
                  "--max-steps", "800")
    lines = dict(line.split(" success IQM ") for line in printed.splitlines()
                 if " success IQM " in line)
    assert set(lines) == {"towards the goal ", "pid + convex     "}
    pid = float(lines["pid + convex     "].split(" %")[0])
    mine = float(lines["towards the goal "].split(" %")[0])
    assert pid > mine  # the straight tilt at the goal gets stuck in the rooms
    better = float(printed.split("P(pid + convex beats towards the goal) = ")[1].split()[0])
    assert better > 0.5


def test_a_board_is_mapped_from_a_picture(tmp_path):
    printed = run("map_from_photo.py", "--save", str(tmp_path / "board.png"))
    assert (tmp_path / "board.png").is_file()
    seen = printed.splitlines()[0]
    holes = int(seen.split(" holes on ")[0].split(", ")[1])
    assert holes == 49 and "(the board has 49 holes)" in seen
    nodes = int(printed.splitlines()[1].split(": ")[1].split()[0])
    assert nodes > 50
    assert np.isfinite(nodes)
