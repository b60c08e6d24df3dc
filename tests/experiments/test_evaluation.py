"""experiments/evaluation.py: the one episode loop, record, summary and suite runner."""

from __future__ import annotations

import io

import numpy as np
import pytest

from experiments.evaluation import (
    Setup,
    Target,
    compare,
    course_progress,
    episode_seed,
    evaluate,
    is_whole_policy,
    paired_time_ratio,
    report,
    resolve_layouts,
    summarize,
    table,
)
from maze import Maze

OPEN = Maze.from_ascii("""
##########
#S.......#
#........#
#........#
#.......G#
##########
""", name="open-eval")


class Still:
    """A low level that never tilts: the ball stays at the start."""

    def reset(self, obs):
        pass

    def act(self, obs, target_xy):
        return np.zeros(2)


class Towards:
    """A whole policy (act(obs)): tilt straight at the goal, gently."""

    def act(self, obs):
        d = np.asarray(obs["desired_goal"][:2], float) - np.asarray(obs["achieved_goal"][:2])
        v = (obs["observation"][6:8] - obs["observation"][4:6]) / 0.01
        return np.clip(2.0 * d / 0.1 - 0.4 * v, -1, 1)


def test_summary_definitions():
    recs = [
        {"layout": "a", "success": True, "in_budget": True, "time_to_goal_s": 4.0,
         "path_length_m": 1.5, "wall_hits": 3, "falls": 0, "arrival_speed_mps": 0.01,
         "pace_mps": 0.3},
        {"layout": "b", "success": False, "in_budget": False, "time_to_goal_s": None,
         "path_length_m": 0.5, "wall_hits": 1, "falls": 1, "holes": 1, "reason": "hole"},
    ]
    s = summarize(recs)
    assert s["success_rate"] == 0.5 and s["success_in_budget"] == 0.5
    assert s["wall_hits"] == 4 and s["hits_per_episode"] == 2.0
    assert s["hits_per_m"] == pytest.approx(4 / 2.0)
    assert s["falls"] == 1 and s["holes"] == 1
    assert s["median_time_to_goal_s"] == 4.0
    assert s["mean_speed_long_mps"] == pytest.approx(1.5 / 4.0) and s["long_episodes"] == 1
    assert s["failures"] == ["b: hole"]
    assert summarize([])["episodes"] == 0


def test_course_progress_counts_in_order():
    course = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
    assert course_progress(course, np.array([[0, 0], [0.2, 0.0]])) == 1  # skipped the middle
    assert course_progress(course, np.array([[0, 0], [0.1, 0.005], [0.2, 0.0]])) == 3


def test_episode_seed_depends_only_on_seed_layout_and_episode():
    assert episode_seed(0, "a", 1) == episode_seed(0, "a", 1)
    assert len({episode_seed(s, n, e) for s in (0, 1) for n in ("a", "b") for e in (0, 1)}) == 8


def test_resolve_layouts_names_what_it_does_not_know():
    assert [m.name for m in resolve_layouts(["classic", OPEN])] == ["classic", "open-eval"]
    assert all(m.meta.get("family") == "rooms" for m in resolve_layouts("rooms", quick=True))
    with pytest.raises(ValueError, match="unknown layout 'nosuch'"):
        resolve_layouts("nosuch")


def test_whole_policy_or_low_level():
    assert is_whole_policy(Towards())
    assert not is_whole_policy(Still())


def test_evaluate_a_low_level_behind_a_planner_and_a_whole_policy():
    still = evaluate(Setup(controller=Still(), planner="convex", label="still",
                           env={"max_episode_steps": 50}), layouts=[OPEN], seeds=[0, 1])
    assert len(still.records) == 2
    assert not any(r["success"] for r in still.records)
    assert all(r["reason"] == "time limit" and r["steps"] == 50 for r in still.records)
    assert all(r["planned_length_m"] > 0.1 for r in still.records)  # it had a plan
    whole = evaluate(Towards(), layouts=[OPEN], seeds=[0], planner=None,
                     **{"keep_episodes": True})
    rec = whole.records[0]
    assert rec["success"], rec
    assert rec["planned_length_m"] is None and rec["time_to_goal_s"] > 0
    assert len(whole.episodes[0].executed) == rec["steps"] + 1


def test_same_seed_same_records_and_seeds_differ():
    setup = Setup(controller="mpc", planner="convex")
    a = compare([setup], layouts=["classic"], seeds=[0, 1])[setup.name]
    b = compare([setup], layouts=["classic"], seeds=[0])[setup.name]
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in a.records]
    assert strip[0] == {k: v for k, v in b.records[0].items() if k != "wall_s"}
    assert strip[0]["start"] != strip[1]["start"]  # the hand's placement differs per seed
    assert a.summary["success_rate"] == 1.0
    ratio, n = paired_time_ratio(a.records, a.records)
    assert ratio == 1.0 and n == 2
    iv = a.interval("success")
    assert iv.value == 1.0 and iv.runs == 2


def test_a_planner_that_cannot_plan_gives_failed_records_not_an_exception():
    walled = Maze.from_ascii("""
#######
#S.#.G#
#..#..#
#######
""", name="walled")
    res = evaluate(Setup(controller=Still(), planner="convex"), layouts=[walled], seeds=[0])
    assert res.records[0]["success"] is False
    assert res.records[0]["reason"].startswith("no plan")


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="seeds"):
        evaluate("mpc", layouts=["classic"], seeds=[-1])
    with pytest.raises(ValueError, match="episodes"):
        evaluate("mpc", layouts=["classic"], episodes=0)
    with pytest.raises(ValueError, match="different names"):
        compare([Setup(), Setup()], layouts=["classic"])


def test_report_and_table_print_what_they_got():
    out = io.StringIO()
    met = report([Target("a", True, "1"), Target("b", False, "2"), Target("c", None, "-")], out)
    text = out.getvalue()
    assert met == 1
    assert "PASS  a: 1" in text and "MISS  b: 2" in text and "n/a   c: -" in text
    assert "1/2 targets met" in text
    t = table({"x": summarize([{"success": True, "path_length_m": 1.0, "wall_hits": 0,
                                "time_to_goal_s": 2.0}])})
    assert "100%" in t and "2.00" in t
