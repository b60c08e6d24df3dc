"""``experiments.evaluate`` as the package exports it, scoring an SB3 model and an act(obs)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import experiments
import maze  # noqa: F401  (registers the env ids)

sb3 = pytest.importorskip("stable_baselines3")


def test_the_package_exports_the_evaluation_api():
    from experiments import evaluation, stats

    assert experiments.evaluate is evaluation.evaluate
    assert experiments.Setup is evaluation.Setup
    assert experiments.probability_of_improvement is stats.probability_of_improvement
    with pytest.raises(AttributeError, match="no attribute"):
        experiments.nothing_here  # noqa: B018
    from experiments import report  # a module of the package, not a name of the library

    assert callable(report.collect)


def test_an_sb3_model_is_driven_as_a_whole_policy():
    env = gym.make("Labyrinth-v0", maze="classic")
    model = sb3.TD3("MultiInputPolicy", env, seed=0, policy_kwargs={"net_arch": [16]})
    env.close()
    res = experiments.evaluate(model, layouts=["classic"], seeds=[0], planner=None,
                               env={"max_episode_steps": 60})
    (rec,) = res.records
    assert rec["steps"] == 60 and rec["waypoints"] is None  # no plan: the model drove
    # the same episode stepped with the model's deterministic actions by hand
    env = gym.make("Labyrinth-v0", maze="classic", max_episode_steps=60)
    obs, _ = env.reset(seed=experiments.evaluation.episode_seed(0, "classic", 0),
                       options={"start": rec["start"], "goal": rec["goal"]})
    path = 0.0
    for _ in range(60):
        before = obs["achieved_goal"].astype(float)
        obs, *_ = env.step(model.predict(obs, deterministic=True)[0])
        path += float(np.linalg.norm(obs["achieved_goal"] - before))
    env.close()
    assert rec["path_length_m"] == pytest.approx(path, rel=1e-6)


def test_an_act_object_is_driven_and_summarised():
    class Still:
        def act(self, obs):
            return np.zeros(2)

    res = experiments.evaluate(Still(), layouts=["classic"], seeds=[0, 1], planner=None,
                               env={"max_episode_steps": 20})
    assert res.summary["episodes"] == 2 and res.summary["success_rate"] == 0.0
    assert all(r["path_length_m"] < 1e-3 for r in res.records)  # a level board: it rests
    iv = res.interval("success")
    assert (iv.value, iv.low, iv.high, iv.runs) == (0.0, 0.0, 0.0, 2)
