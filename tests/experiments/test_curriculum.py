"""The training curriculum (``task.curriculum``, :mod:`rl.curriculum`) on tiny budgets."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from experiments.config import ConfigError
from experiments.training import build_env, build_vector_env, curriculum_of, run_training
from maze.wrappers import MultiLayoutEnv
from rl import DDPG
from tests.experiments.helpers import assert_same_actor

# One epoch of one cycle of one episode on two built-in layouts and one small 2 cm grid (two
# layout groups: ``layouts`` and ``generated``).
TINY = [
    "task=local", "task.layouts=[open,classic]",
    "task.generated=[{kind: backtracker, size: 5, seed: 1000, count: 1}]",
    "task.budget.n_epochs=1", "task.budget.n_cycles=1", "task.budget.n_episodes_per_cycle=1",
    "task.budget.n_batches=2", "task.budget.n_eval_episodes=2", "final_eval_episodes=0",
    "rl.agent.hidden_sizes=[32,32]", "rl.replay.capacity=8", "rl.schedule.batch_size=16",
    "progress=false",
]
# Open hops first (short), then the grid alone (advancing only on a perfect evaluation), then
# both groups.
STAGES = ("task.curriculum=["
          "{weights: {layouts: 1}, goal: {min_goal_dist: 0.02, max_goal_dist: 0.025}, "
          "advance_at: 0.0}, "
          "{weights: {generated: 1}, advance_at: 1.0}, "
          "{weights: {layouts: 1, generated: 1}}]")


def stage_scalars(tb_dir: Path) -> list[float]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    values = []
    for path in sorted(tb_dir.rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(path))
        acc.Reload()
        if "curriculum/stage" in acc.Tags()["scalars"]:
            values += [e.value for e in acc.Scalars("curriculum/stage")]
    return values


def test_stages_advance_when_the_evaluation_success_reaches_their_threshold(compose_cfg,
                                                                           tmp_path):
    info = run_training(compose_cfg("train", [*TINY, STAGES, "task.budget.n_epochs=3"]),
                        tmp_path)
    rates = [e["success_rate"] for e in info["success_per_epoch"]]
    # Stage 0 (threshold 0) gives way after epoch 1; stage 1 only after a perfect epoch 2.
    expected = [0, 1, 2 if rates[1] >= 1.0 else 1]
    record = json.loads((tmp_path / "result.json").read_text())["curriculum"]
    assert record["stage_per_epoch"] == expected
    assert record["stage_began"] == [1, 2, 3][:expected[-1] + 1]
    assert record["next_stage"] == 2 if rates[1] >= 1.0 or rates[2] >= 1.0 else 1
    assert stage_scalars(tmp_path / "tb") == [float(s) for s in expected]
    extra = DDPG.read_checkpoint(tmp_path / "checkpoints" / "last.pt")["extra"]
    assert extra["curriculum"]["stage"] == record["next_stage"]


def test_training_episodes_are_drawn_from_the_stage(compose_cfg, tmp_path):
    run_training(compose_cfg("train", [*TINY, STAGES, "task.budget.n_episodes_per_cycle=4"]),
                 tmp_path)
    with np.load(tmp_path / "checkpoints" / "replay-000001.npz") as replay:
        first_hop = np.linalg.norm(replay["desired_goal"][:, 0] - replay["achieved_goal"][:, 0],
                                   axis=1)
    assert len(first_hop) == 4
    # The stage's hops of 2-2.5 cm (the task's own are 2-8 cm), from a ball at rest.
    assert np.all((first_hop > 0.0195) & (first_hop < 0.0255)), first_hop


def test_every_training_env_gets_the_stage_and_the_evaluation_env_keeps_the_task(compose_cfg):
    cfg = compose_cfg("train", [*TINY, STAGES, "+task.n_envs=2"])
    curriculum = curriculum_of(cfg.task)
    env = build_vector_env(cfg.task)
    eval_env = build_env(cfg.task, evaluation=True)
    try:
        subs = [e.unwrapped for e in env.envs]
        assert all(isinstance(s, MultiLayoutEnv) for s in subs)
        for s in subs:  # each env holds a layout of each group (a plain split would not)
            assert set(s.groups) == {"layouts", "generated"}
        for stage, group, max_dist in ((0, "layouts", 0.025), (1, "generated", 0.08),
                                       (2, None, 0.08)):
            curriculum.stage = stage
            curriculum.apply(env)
            for s in subs:
                share = {g: sum(w for w, h in zip(s.weights, s.groups, strict=True) if h == g)
                         for g in set(s.groups)}
                if group is None:
                    assert share == pytest.approx({"layouts": 0.5, "generated": 0.5})
                else:
                    assert share[group] == pytest.approx(1.0)
                assert {e.unwrapped.max_goal_dist for e in s.envs} == {max_dist}
            env.reset(seed=0)
            drawn = set()
            for s in subs:
                for _ in range(6):
                    s.reset()
                    drawn.add(s.groups[s.index])
            assert drawn == ({group} if group else {"layouts", "generated"})
        base = eval_env.unwrapped
        assert base.groups is None and np.allclose(base.weights, 1 / 3)
        assert {e.unwrapped.max_goal_dist for e in base.envs} == {0.08}
    finally:
        env.close()
        eval_env.close()


def test_a_resumed_run_goes_on_in_its_stage(compose_cfg, tmp_path, caplog):
    stages = ("task.curriculum=[{weights: {layouts: 1}, advance_at: 0.0}, "
              "{weights: {generated: 1}, advance_at: 0.0}, {weights: {layouts: 1}}]")
    two = [*TINY, stages, "task.budget.n_epochs=2"]
    straight = run_training(compose_cfg("train", two), tmp_path / "straight")
    run_training(compose_cfg("train", [*TINY, stages]), tmp_path / "cut")
    last = tmp_path / "cut" / "checkpoints" / "last.pt"
    assert DDPG.read_checkpoint(last)["extra"]["curriculum"]["stage"] == 1
    resumed = run_training(compose_cfg("train", [*two, f"resume={last}"]), tmp_path / "resumed")
    assert resumed["curriculum"]["stage_per_epoch"] == [0, 1] == \
        straight["curriculum"]["stage_per_epoch"]
    assert resumed["curriculum"]["next_stage"] == 2
    assert resumed["total_agent_steps"] == straight["total_agent_steps"]
    assert resumed["success_per_epoch"] == straight["success_per_epoch"]
    assert_same_actor(tmp_path / "straight" / "checkpoints" / "last.pt",
                      tmp_path / "resumed" / "checkpoints" / "last.pt")
    # A checkpoint of a run without a curriculum still loads, and resumes in stage 0.
    run_training(compose_cfg("train", TINY), tmp_path / "plain")
    plain_last = tmp_path / "plain" / "checkpoints" / "last.pt"
    with caplog.at_level("WARNING"):
        old = run_training(compose_cfg("train", [*two, f"resume={plain_last}"]), tmp_path / "old")
    assert old["curriculum"]["stage_per_epoch"] == [0, 0]
    assert any("no curriculum stage" in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize(("stages", "named"), [
    ("[{weights: {layouts: 1}, advance_at: 0.5}, {weights: {holes: 1}}]",
     "task.curriculum[1].weights.holes: unknown group; groups: layouts, generated"),
    ("[{weights: {layouts: 1, generated: -1}, advance_at: 0.5}]",
     "task.curriculum[0].weights.generated: must be >= 0, got -1"),
    ("[{weights: {layouts: 1}, advance_at: 0.5}, {weights: {layouts: 0, generated: 0}}]",
     "task.curriculum[1].weights: all weights are 0"),
    ("[{weights: {layouts: 1}, advance_at: 1.01}, {weights: {generated: 1}}]",
     "task.curriculum[0].advance_at: must be a success rate in [0, 1], got 1.01"),
    ("[{weights: {layouts: 1}, advance_at: -0.1}, {weights: {generated: 1}}]",
     "task.curriculum[0].advance_at: must be a success rate in [0, 1], got -0.1"),
    ("[{weights: {layouts: 1}, advance_at: 0.5}, {weights: {generated: 1}, "
     "goal: {max_goal: 0.05}}]",
     "task.curriculum[1].goal.max_goal: unknown key; known: min_goal_dist, max_goal_dist"),
    ("[{weights: {layouts: 1}, goal: {max_goal_dist: 0.01}}]",
     "task.curriculum[0].goal: need min_goal_dist <= max_goal_dist"),
    ("[{weights: {layouts: 1}}, {weights: {generated: 1}}]",
     "task.curriculum[0].advance_at: needed"),
    ("[{weights: {lattices: 1}}]",
     "task.curriculum[0].weights.lattices: the task has no layouts in this group"),
    ("[{weights: {layouts: 1}, advance: 0.5}]",
     "task.curriculum[0]: unknown key(s) ['advance']"),
])
def test_bad_stages_are_named_before_anything_is_built(compose_cfg, tmp_path, stages, named):
    with pytest.raises(ConfigError, match=re.escape(named)):
        run_training(compose_cfg("train", [*TINY, f"task.curriculum={stages}"]), tmp_path)
    assert not (tmp_path / "tb").exists()


def test_a_curriculum_of_the_tasks_own_mix_trains_bitwise_as_none(compose_cfg, tmp_path):
    two = ["task.layouts=[open,classic]", "task.generated=[]", "task.budget.n_epochs=2"]
    plain = run_training(compose_cfg("train", [*TINY, *two, "task.curriculum=null"]),
                         tmp_path / "plain")
    # One stage: the task's own layouts, uniform, with task.env's hops.
    same = run_training(compose_cfg("train", [*TINY, *two,
                                              "task.curriculum=[{weights: {layouts: 1}}]"]),
                        tmp_path / "same")
    assert plain["curriculum"] is None and not stage_scalars(tmp_path / "plain" / "tb")
    assert same["curriculum"]["stage_per_epoch"] == [0, 0]
    assert plain["success_per_epoch"] == same["success_per_epoch"]
    assert plain["total_agent_steps"] == same["total_agent_steps"]
    assert_same_actor(tmp_path / "plain" / "checkpoints" / "last.pt",
                      tmp_path / "same" / "checkpoints" / "last.pt")


def test_a_course_stage_plays_hops_along_the_plan_of_a_hard_board(compose_cfg):
    # task.courses: hard boards whose hops follow the course planner's plan (maze.path_hops).
    cfg = compose_cfg("train", [*TINY, "+task.courses=[{seed: 2100, count: 1, size: [0.276, "
                                       "0.231]}]", "task.curriculum=[{weights: {courses: 1}}]"])
    env = build_env(cfg.task)
    multi = env.unwrapped
    assert isinstance(multi, MultiLayoutEnv)
    course = [e.unwrapped for e, g in zip(multi.envs, multi.groups, strict=True)
              if g == "courses"]
    assert [e.maze.name for e in course] == ["hard-s2100"]
    assert all(e.unwrapped.hop_path is None for e, g in zip(multi.envs, multi.groups,
                                                             strict=True) if g != "courses")
    multi.set_mix({"courses": 1})  # (the stage, as training sets it)
    for seed in range(4):  # only the course is played: every start lies on its plan
        obs, _ = env.reset(seed=seed)
        assert multi.current.unwrapped is course[0]
        path = course[0].hop_path
        p, _ = path.at(path.where)
        assert np.hypot(*(obs["achieved_goal"][:2] - p[0])) < 1e-6
    env.close()


@pytest.mark.parametrize(("override", "named"), [
    ("task.courses=[{seed: 2100, size: [0.276, 0.231], holes: 3}]",
     "task.courses: unknown key(s) ['holes']"),
    ("task.env_id=Labyrinth-v0", "task.courses: hops along a course need env_id "
                                 "LabyrinthLocal-v0"),
])
def test_bad_courses_are_named(compose_cfg, override, named):
    cfg = compose_cfg("train", [*TINY, "+task.courses=[{seed: 2100, size: [0.276, 0.231]}]",
                                override])
    with pytest.raises(ConfigError, match=re.escape(named)):
        build_env(cfg.task)


def test_a_tracking_board_follows_a_whole_stretch_and_its_policy_records_the_goal(compose_cfg):
    from experiments.training import goal_spec
    from rl.tracking import FollowerGoals

    cfg = compose_cfg("train", ["task=track_follow", "task.tracking=[{seed: 2200, count: 1, "
                                                     "size: [0.276, 0.231], stretch: 0.2}]"])
    for evaluation in (False, True):  # the whole stretch in training and evaluation
        env = build_env(cfg.task, evaluation=evaluation)
        follow = env.env if not isinstance(env, FollowerGoals) else env
        while not isinstance(follow, FollowerGoals):
            follow = follow.env
        assert follow.stretch == 0.2 and follow.ahead_steps == cfg.task.action_repeat == 2
        assert follow.max_steps == cfg.task.max_episode_steps * cfg.task.chain_hops
        env.close()
    assert goal_spec(cfg.task) == {"ahead_steps": 2, "boost": 0.03}
    assert goal_spec(compose_cfg("train", ["task=track"]).task) is None
    with pytest.raises(ConfigError, match="task.tracking_boost: must be a positive speed"):
        goal_spec(compose_cfg("train", ["task=track_follow", "task.tracking_boost=0"]).task)
