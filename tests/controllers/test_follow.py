import re

import numpy as np
import pytest

import planners
from controllers import PlanFollower, make_controller
from maze import Maze
from maze.env import LabyrinthEnv
from tests.controllers.helpers import N_COMMANDS


@pytest.fixture(scope="module")
def classic():
    m = Maze.named("classic")
    env = LabyrinthEnv(m, max_steps=3000)
    yield m, env, planners.build("convex", m, clearance=0.00735, seed=0)
    env.close()


def run(env, follower, steps, obs=None, info=None):
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(follower.act(obs, info))
        if term or trunc:
            break
    return obs, info


def test_follows_the_plan_to_the_goal(classic):
    m, env, graph = classic
    f = PlanFollower(maze=m, planner=graph, low=make_controller("mpc", env=env,
                                                                n_commands=N_COMMANDS))
    obs, _ = env.reset(seed=0)
    f.reset(obs)
    np.testing.assert_allclose(f.path[0], obs["achieved_goal"], atol=1e-6)
    np.testing.assert_allclose(f.path[-1], obs["desired_goal"], atol=1e-6)
    assert len(f.path) > 5  # classic's start and goal are far apart, around corners
    first = f.waypoint.copy()
    obs, info = run(env, f, 3000, obs)
    assert info["is_success"] and not info["fell"]
    assert f.replans == 0
    # The waypoints were fed in order: the ball passed near each planned point.
    ex = f.executed
    gaps = np.linalg.norm(ex[:, None, :] - f.path[None, 1:-1, :], axis=2).min(axis=0)
    assert gaps.max() < 0.012
    assert not np.allclose(first, f.waypoint)


def test_replans_after_the_ball_is_knocked_off_its_path(classic):
    m, env, graph = classic
    f = PlanFollower(maze=m, planner=graph, low=make_controller("mpc", env=env,
                                                                n_commands=N_COMMANDS))
    obs, _ = env.reset(seed=0)
    f.reset(obs)
    obs, info = run(env, f, 100, obs)
    old = f.path.copy()
    # Knock the ball into a corridor out of sight of its waypoint (row 7, col 12: east side).
    elsewhere = m.cell_to_world((7, 12))
    assert not m.segment_clear(elsewhere, f.waypoint, 0.003)
    env.board.reset(elsewhere, goal_xy=env.goal)
    obs, info = run(env, f, 3000, obs, info)
    assert f.replans >= 1
    assert f.replan_reasons[0] == "lost sight"
    # Replanned from where the ball was then: a point of its track near the knock.
    start = f.paths[1][0]
    assert np.linalg.norm(f.executed - start, axis=1).min() < 1e-6
    assert np.linalg.norm(start - elsewhere) < 0.03
    assert not np.array_equal(f.path, old)
    assert info["is_success"]


def test_flat_baseline_drives_straight_at_the_goal(open_env):
    c = make_controller("mpc", env=open_env, n_commands=N_COMMANDS)
    f = PlanFollower(maze=open_env.maze, planner=None, low=c)
    obs, _ = open_env.reset(seed=0, options={"start": (-0.06, -0.05), "goal": (0.07, 0.06)})
    f.reset(obs)
    assert f.path.shape == (2, 2)
    obs, info = run(open_env, f, 400, obs)
    assert info["is_success"] and f.replans == 0


def test_unreachable_goal_raises_no_path_at_reset():
    m = Maze.from_ascii("#######\n#S.#..#\n#..#.G#\n#######\n")
    env = LabyrinthEnv(m)
    try:
        f = PlanFollower(maze=m, planner="astar", low=make_controller("direction", env=env))
        obs, _ = env.reset(seed=0)
        with pytest.raises(planners.NoPath):
            f.reset(obs)
    finally:
        env.close()


def test_unknown_planner_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown planner 'dfs'") as err:
        PlanFollower(maze=Maze.named("open"), planner="dfs", low=make_controller("direction"))
    assert "convex" in str(err.value)


def test_a_policy_with_only_reset_and_act_follows_a_plan(classic):
    from tests.experiments.policies import SteerPolicy

    m, env, graph = classic
    policy = SteerPolicy()
    assert not hasattr(policy, "physics") and not hasattr(policy, "dt")
    f = PlanFollower(maze=m, planner=graph, low=policy, ball_radius=env.board.ball.radius,
                     dt=env.dt)
    obs, info = env.reset(seed=0, options={"start": m.cell_to_world(m.start),
                                           "goal": m.cell_to_world(m.goal)})
    f.reset(obs)
    obs, info = run(env, f, 3000, obs)
    assert info["is_success"] and policy.resets == 1 and len(f.path) > 2
    # The same numbers read from the env.
    g = PlanFollower(maze=m, planner=graph, low=SteerPolicy(), env=env)
    assert (g.clearance, g.dt) == (f.clearance, f.dt)


def test_a_policy_without_physics_needs_its_ball_radius(classic):
    from tests.experiments.policies import NoAct, SteerPolicy

    m, _, graph = classic
    with pytest.raises(ValueError, match="ball_radius is needed.*pass ball_radius="):
        PlanFollower(maze=m, planner=graph, low=SteerPolicy(), dt=0.01)
    with pytest.raises(TypeError, match=r"low=NoAct has no act\(\) method"):
        PlanFollower(maze=m, planner=graph, low=NoAct(), ball_radius=0.00635, dt=0.01)
    with pytest.raises(ValueError, match="radius must be a positive number of metres"):
        PlanFollower(maze=m, planner=graph, low=SteerPolicy(), ball_radius=0.00635, dt=0.01,
                     radius=-1.0)


# ---------------------------------------------------------------------- the moving reference
@pytest.fixture(scope="module")
def tracked(classic):
    """One episode of cmpc following classic's plan with its speed profile."""
    m, env, graph = classic
    c = make_controller("cmpc", env=env, n_commands=N_COMMANDS)
    f = PlanFollower(maze=m, planner=graph, low=c)
    assert f.tracking  # cmpc takes a reference, so the follower hands it one
    obs, info = env.reset(seed=0)
    f.reset(obs)
    refs, speeds = [], []
    orig = c.act

    def spy(obs, target_xy, reference=None):
        refs.append(reference)
        return orig(obs, target_xy, reference=reference)

    c.act = spy
    for _ in range(3000):
        obs, _, term, trunc, info = env.step(f.act(obs, info))
        speeds.append(info["speed"])
        if term or trunc:
            break
    return f, refs, np.array(speeds), info


def test_tracking_passes_waypoints_at_speed_and_arrives_slowly(tracked):
    f, refs, speeds, info = tracked
    assert info["is_success"]
    assert info["speed"] <= 0.02  # the goal is reached slowly
    ex = f.executed
    path = f.paths[0]
    inner = path[1:-1]
    # At the step nearest to each inner waypoint the ball was moving: no stop at waypoints.
    nearest = np.linalg.norm(ex[:, None, :] - inner[None], axis=2).argmin(axis=0)
    passing = speeds[np.clip(nearest, 0, len(speeds) - 1)]
    assert np.median(passing) > 0.04


def test_the_reference_follows_the_plan_and_its_profile(tracked):
    f, refs, _, _ = tracked
    assert all(r is not None for r in refs)
    ref = refs[len(refs) // 3]
    assert ref.pos.shape == (f.horizon, 2) and ref.vel.shape == (f.horizon, 2)
    # Every reference point lies on a plan of the episode, never faster than its top speed.
    dense = np.vstack([np.vstack([a + t[:, None] * (b - a) for a, b in zip(p[:-1], p[1:],
                                                                           strict=True)])
                       for p in f.paths for t in [np.linspace(0.0, 1.0, 200)]])
    for p in ref.pos:
        assert np.linalg.norm(dense - p, axis=1).min() < 1e-3
    assert np.hypot(*ref.vel.T).max() <= f.max_speed + 1e-9


def test_tracking_replans_when_the_ball_leaves_the_corridor(classic):
    m, env, graph = classic
    c = make_controller("cmpc", env=env, n_commands=N_COMMANDS)
    f = PlanFollower(maze=m, planner=graph, low=c, lost_steps=5)
    obs, info = env.reset(seed=0)
    f.reset(obs)
    obs, info = run(env, f, 60, obs)
    elsewhere = m.cell_to_world((7, 12))  # a corridor on the east side, off the plan
    env.board.reset(elsewhere, goal_xy=env.goal)
    obs, info = run(env, f, 20, obs, info)
    assert f.replans >= 1
    assert f.replan_reasons[0] in ("left the corridor", "lost sight")
    assert np.linalg.norm(f.paths[-1][0] - elsewhere) < 0.02


def test_controllers_that_cannot_track_get_waypoints(classic):
    m, env, graph = classic
    f = PlanFollower(maze=m, planner=graph, low=make_controller("pid", env=env,
                                                                n_commands=N_COMMANDS))
    assert not f.tracking and f.profiles == []
    with pytest.raises(ValueError, match="speed_profile=True needs a low level"):
        PlanFollower(maze=m, planner=graph, low=make_controller("pid", env=env,
                                                                n_commands=N_COMMANDS),
                     speed_profile=True)


def test_a_graph_of_another_maze_is_refused():
    graph = planners.build("convex", "classic")
    with pytest.raises(ValueError, match="built on 'classic'.*not on 'open'"):
        PlanFollower(maze=Maze.named("open"), planner=graph, low=make_controller("direction"))


@pytest.mark.parametrize(("option", "value", "named"), [
    ("horizon", 0, "horizon must be an integer >= 1 (reference steps), got 0"),
    ("lost_steps", -3, "lost_steps must be an integer >= 1, got -3"),
    ("max_hits", 1.5, "max_hits must be an integer >= 1, got 1.5"),
    ("early_speed", float("nan"), "early_speed must be a finite number >= 0, got nan"),
    ("max_speed", np.float64(-0.001), "max_speed must be a positive number, got -0.001"),
])
def test_bad_follower_options_are_named_with_plain_numbers(option, value, named):
    with pytest.raises(ValueError, match=re.escape(named)):
        PlanFollower(maze=Maze.named("open"), low=make_controller("direction"), **{option: value})


# ---------------------------------------------------------------------- corridor and racing line
@pytest.fixture(scope="module")
def l_setup():
    from tests.planners.test_corridor import R, l_board

    m = l_board()
    env = LabyrinthEnv(m, max_steps=600)
    graph = planners.build("convex", m, clearance=R + 1e-3, hole_clearance=1e-3, seed=0)
    low = make_controller("cmpc", env=env, n_commands=N_COMMANDS)
    yield m, env, graph, low
    env.close()


def test_the_follower_hands_over_the_corridor_and_the_racing_line(l_setup):
    m, env, graph, low = l_setup
    f = PlanFollower(maze=m, planner=graph, low=low, env=env)
    obs, _ = env.reset(seed=0, options={"start": m.start_xy, "goal": m.goal_xy})
    f.reset(obs)
    tracker = f._tracker
    assert tracker.corridor is not None and tracker.trajectory is not None
    assert f.trajectories == [tracker.trajectory] and f.corridor_failures == 0
    seen = []
    orig = low.act

    def spy(obs, target, reference=None):
        seen.append(reference)
        return orig(obs, target, reference=reference)

    low.act = spy
    try:
        run(env, f, 5, obs)
    finally:
        del low.act
    ref = seen[-1]
    assert ref.corridor is tracker.corridor
    # each reference point lies in the corridor region handed with it
    for p, j in zip(ref.pos, ref.regions, strict=True):
        assert tracker.corridor.regions[j].contains(p, 1e-9)


def test_a_plan_the_corridor_cannot_hold_falls_back_by_name(l_setup, monkeypatch, caplog):
    """A plan through a wall (a graph that returns one) gets no corridor: named in the log,
    counted, followed as before; a racing line that cannot be solved likewise."""
    from planners.trajectory import TrajectoryError

    m, env, graph, low = l_setup
    bad = np.array([m.start_xy, (-0.045, 0.006), m.goal_xy])  # cuts the inner corner
    monkeypatch.setattr(graph, "plan", lambda a, b, shortcut=False: bad)
    f = PlanFollower(maze=m, planner=graph, low=low, env=env)
    obs, _ = env.reset(seed=0, options={"start": m.start_xy, "goal": m.goal_xy})
    with caplog.at_level("WARNING"):
        f.reset(obs)
    assert f.corridor_failures == 1 and f._tracker.corridor is None
    assert "no corridor for the plan" in caplog.text and "segment 1" in caplog.text
    run(env, f, 5, obs)  # nothing raises in the episode
    monkeypatch.undo()

    def failing(*args, **kwargs):
        raise TrajectoryError("the line's QP was not solved by clarabel: MaxIterations")

    monkeypatch.setattr("planners.trajectory.racing_line", failing)
    f = PlanFollower(maze=m, planner=graph, low=low, env=env)
    f.reset(obs)
    assert f.trajectory_failures == 1 and f._tracker.trajectory is None
    assert f._tracker.corridor is not None  # the corridor still goes with the plan
    run(env, f, 5, obs)


def test_bad_corridor_options_are_named(l_setup):
    m, env, graph, low = l_setup
    for key, value, match in (("jerk_share", 0.0, "jerk_share"),
                              ("line_accel_share", 1.5, "line_accel_share"),
                              ("line_solver", "cplex", "line_solver must be 'qp' or 'nlp'")):
        with pytest.raises(ValueError, match=match):
            PlanFollower(maze=m, planner=graph, low=low, env=env, **{key: value})


class _Tap:
    """A low level that keeps the references it is handed."""

    def __init__(self, boost: float) -> None:
        self.reference_boost, self.refs = boost, []

    def reset(self, obs) -> None:
        del obs

    def act(self, obs, target_xy, reference=None):
        del obs, target_xy
        self.refs.append(reference)
        return np.zeros(2)


def test_a_low_level_with_a_reference_boost_is_asked_for_more_speed():
    # A ball rolled gently down a long straight, slower than the plan's profile allows: the
    # plain reference starts from its speed, a boosted one boost m/s faster.
    m = Maze.from_geometry(size=(0.4, 0.1), walls=[], holes=[], start=(-0.15, 0.0),
                           goal=(0.15, 0.0))
    env = LabyrinthEnv(m, max_steps=400)
    speeds = {}
    for boost in (0.0, 0.05):
        obs, _ = env.reset(seed=0)
        tap = _Tap(boost)
        f = PlanFollower(maze=m, planner=None, low=tap, env=env, speed_profile=True)
        f.reset(obs)
        for _ in range(40):
            f.act(obs)
            obs, *_ = env.step(np.array([0.1, 0.0], dtype=np.float32))
        f.act(obs)
        speeds[boost] = float(np.hypot(*tap.refs[-1].vel[0]))
    env.close()
    assert speeds[0.0] >= 0.02
    assert speeds[0.0] + 0.025 <= speeds[0.05] <= speeds[0.0] + 0.05 + 0.01  # (profile-capped)
