"""The one evaluation library: episodes, their records, summaries with confidence intervals.

Every entry point and benchmark scores a policy through this module (the habit of SB3's
``evaluate_policy``): ``experiments.run`` for its episodes, each ``bench`` for its tables. One
episode loop (:func:`run_episode`), one record schema, one summary (:func:`summarize`), one way
to run a setup over layouts and seeds (:func:`evaluate`, :func:`compare`), one way to print
targets (:func:`report`)::

    from experiments.evaluation import Setup, evaluate, report, Target
    result = evaluate(Setup(controller="cmpc", planner="convex"), layouts="boards",
                      seeds=range(5))
    result.summary["success_rate"]            # over every episode
    result.by("family")                       # {family: summary}
    result.interval("success")                # IQM across seeds, stratified-bootstrap 95 % CI
    report([Target("0 falls", result.summary["falls"] == 0, str(result.summary["falls"]))])

A *policy* may be a :class:`Setup` (a controller by name behind a planner), a controller name,
a low level (any object with ``act(obs, target_xy)``: driven behind the setup's planner by a
:class:`controllers.PlanFollower`), or a whole policy (``act(obs)``, or a Stable-Baselines3
model with ``predict``) that drives the ball itself.

Seeds: each seed draws its own episodes (the start moved by up to ``jitter`` on each axis, as a
hand places the ball; random starts and goals with ``random_start_goal``; the env's own draws,
such as sampled perturbations) from ``np.random.SeedSequence([seed, layout, episode])``, so the
same seed gives the same episodes for every setup, in any order and on any machine. Nothing
here reads a clock to decide anything (wall time is recorded, never used).
"""

from __future__ import annotations

import dataclasses
import inspect
import logging
import math
import os
import time
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from experiments import stats

log = logging.getLogger(__name__)

COURSE_GATE = 0.02  # m: a course waypoint is passed when the ball comes this close to it
BUDGET_BASE_S = 10.0  # s: a finish counts "in budget" within BUDGET_BASE_S + BUDGET_PER_M_S * route
BUDGET_PER_M_S = 3.0  # s per metre of the planned route
LONG_PATH_M = 1.0  # m: paths at least this long enter the mean speed on long paths
DEFAULT_JITTER = 0.001  # m: how far a hand's placement moves a fixed start, each axis


# --------------------------------------------------------------------------- one episode
def course_progress(course: np.ndarray, executed: np.ndarray, gate: float = COURSE_GATE) -> int:
    """How many of a course's waypoints the ball passed in order: the next waypoint counts once
    the ball comes within ``gate`` metres of it (the start counts as passed)."""
    passed = 0
    course = np.asarray(course, dtype=float)
    for p in np.asarray(executed, dtype=float):
        while passed < len(course) and math.hypot(*(p - course[passed])) <= gate:
            passed += 1
    return passed


@dataclass
class Episode:
    """One episode: its record (JSON-ready, :func:`run_episode` lists the keys) and what a
    picture needs.

    Attributes:
        record: the episode's figures.
        executed: ``(T, 2)`` ball positions, m.
        speeds: ``(T,)`` ball speeds after each step, m/s.
        paths: the plans followed (the first plan first), each ``(K, 2)``.
        frames: video frames when asked for.
        events: ``(step, kind, (x, y))`` of wall contacts ("hit") and the fall ("hole" /
            "fell"), for pictures.
    """

    record: dict[str, Any]
    executed: np.ndarray
    speeds: np.ndarray
    paths: list[np.ndarray] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    events: list[tuple[int, str, tuple[float, float]]] = field(default_factory=list)


class PolicyDriver:
    """A whole policy (``act(obs)`` or an SB3 model's ``predict``) in the follower's place: it
    drives the ball itself, with no plan."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.paths: list[np.ndarray] = []
        self.replans = 0
        self.replan_reasons: list[str] = []

    def reset(self, obs: dict) -> None:
        if callable(getattr(self.policy, "reset", None)):
            self.policy.reset(obs)

    def act(self, obs: dict, info: dict | None = None) -> np.ndarray:
        del info
        if callable(getattr(self.policy, "predict", None)) and not callable(
                getattr(self.policy, "act", None)):
            action, _ = self.policy.predict(obs, deterministic=True)
            return np.asarray(action, dtype=np.float64)
        return np.asarray(self.policy.act(obs), dtype=np.float64)


def _counters(driver) -> dict[str, int]:
    """Running counters of the driver's low level that an episode reports as differences."""
    low = getattr(driver, "low", None)
    out = {}
    for key in ("fallbacks", "solves", "soft_rows"):
        v = getattr(low, key, None)
        if isinstance(v, int | np.integer):
            out[key] = int(v)
    return out


def run_episode(env, driver, options: dict | None = None, seed: int | None = 0, *,
                video: bool = False, video_every: int = 4) -> Episode:
    """The one episode loop: reset, then ``driver.act(obs, info)`` until the env ends it.

    Args:
        env: a ``Labyrinth-v0`` env (``gym.make``).
        driver: a :class:`controllers.PlanFollower` or a :class:`PolicyDriver`: ``reset(obs)``
            and ``act(obs, info)``.
        options: the env's reset options (``start``, ``goal``), or None for its own draw.
        seed: the env's reset seed.
        video: keep a frame every ``video_every`` steps (the env must render ``rgb_array``).

    Returns:
        The :class:`Episode`. Its record: ``start``, ``goal`` (m), ``success``, ``reason`` (None,
        ``no plan: ...``, ``hole``, ``fell``, ``time limit``, or an exception), ``steps``,
        ``time_s`` (simulated), ``time_to_goal_s`` and ``arrival_speed_mps`` (successes),
        ``path_length_m`` (executed), ``planned_length_m`` and ``waypoints`` (first plan),
        ``wall_hits``, ``replans``, ``replan_reasons``, ``falls`` (0/1), ``holes`` (0/1),
        ``budget_s`` (``10 s + 3 s/m`` of the planned route), ``in_budget``, ``pace_mps``
        (planned length over time, successes), on a layout with a course ``course_waypoints``
        and ``course_passed``, and the low level's counters over the episode (``fallbacks``,
        ``solves``) where it keeps them.
    """
    import planners

    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    dt = float(base.dt)
    rec: dict[str, Any] = {
        "start": [float(v) for v in base.start], "goal": [float(v) for v in base.goal],
        "success": False, "reason": None, "steps": 0, "time_s": 0.0, "time_to_goal_s": None,
        "arrival_speed_mps": None, "path_length_m": 0.0, "planned_length_m": None,
        "waypoints": None, "wall_hits": 0, "replans": 0, "replan_reasons": [], "falls": 0,
        "holes": 0, "budget_s": None, "in_budget": False, "pace_mps": None,
    }
    executed = [np.asarray(obs["achieved_goal"], dtype=np.float64)[:2].copy()]
    speeds: list[float] = []
    before = _counters(driver)
    try:
        driver.reset(obs)
    except (planners.NoPath, ValueError) as exc:
        rec["reason"] = f"no plan: {exc}"
        return Episode(rec, np.asarray(executed), np.zeros(0))
    frames = [env.render()] if video else []
    events: list[tuple[int, str, tuple[float, float]]] = []
    step_info: dict | None = None
    terminated = truncated = False
    while not (terminated or truncated):
        action = driver.act(obs, step_info)
        obs, _, terminated, truncated, step_info = env.step(action)
        ball = np.asarray(obs["achieved_goal"], dtype=np.float64)[:2].copy()
        executed.append(ball)
        speeds.append(float(step_info["speed"]))
        if step_info.get("collisions_step"):
            events.append((int(step_info["steps"]), "hit", (float(ball[0]), float(ball[1]))))
        if video and step_info["steps"] % video_every == 0:
            frames.append(env.render())
    info = step_info if step_info is not None else info
    ex = np.asarray(executed)
    paths = [np.asarray(p, dtype=float) for p in getattr(driver, "paths", [])]
    rec.update(
        success=bool(info["is_success"]), steps=int(info["steps"]),
        time_s=float(info["steps"]) * dt,
        path_length_m=float(np.linalg.norm(np.diff(ex, axis=0), axis=1).sum()),
        wall_hits=int(info["collisions"]), replans=int(getattr(driver, "replans", 0)),
        replan_reasons=list(getattr(driver, "replan_reasons", [])),
        falls=int(bool(info["fell"] or info["hole"])), holes=int(bool(info["hole"])),
    )
    if paths:
        rec["planned_length_m"] = float(np.linalg.norm(np.diff(paths[0], axis=0), axis=1).sum())
        rec["waypoints"] = int(len(paths[0]))
    route = rec["planned_length_m"]
    if route is None:
        route = float(np.hypot(*(np.asarray(base.goal) - np.asarray(base.start))))
    rec["budget_s"] = BUDGET_BASE_S + BUDGET_PER_M_S * route
    course = getattr(base.maze, "course", None)
    if course is not None:
        rec["course_waypoints"] = int(len(course))
        rec["course_passed"] = course_progress(course, ex)
    if rec["success"]:
        rec["time_to_goal_s"] = rec["time_s"]
        rec["arrival_speed_mps"] = float(info["speed"])
        rec["in_budget"] = rec["time_to_goal_s"] <= rec["budget_s"] + 1e-9
        if route > 0:
            rec["pace_mps"] = route / rec["time_to_goal_s"]
    else:
        rec["reason"] = "fell" if info["fell"] else "hole" if info["hole"] else "time limit"
        if rec["falls"]:
            events.append((rec["steps"], rec["reason"], (float(ex[-1, 0]), float(ex[-1, 1]))))
    after = _counters(driver)
    for key, v in after.items():
        rec[key] = v - before.get(key, 0)
    return Episode(rec, ex, np.asarray(speeds), paths, frames, events)


# --------------------------------------------------------------------------- summaries
def _median(values) -> float | None:
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return float(np.median(vals)) if vals else None


def summarize(records: Sequence[dict]) -> dict[str, Any]:
    """The one summary of episode records (any mix of layouts, seeds and setups).

    Rates are over all episodes; medians over successful episodes; counts are totals.

    Returns:
        ``episodes``, ``success_rate``, ``success_in_budget`` (finished within ``10 s + 3 s``
        per metre of route), ``falls``, ``holes``, ``wall_hits`` (total), ``hits_per_episode``,
        ``hits_per_m`` (total hits over total executed path), ``replans``, ``fallbacks``,
        ``median_time_to_goal_s``, ``median_path_length_m``, ``median_arrival_speed_mps``,
        ``median_pace_mps``, ``mean_speed_long_mps`` (mean of path / time over successes whose
        path is at least 1 m) with ``long_episodes``, ``course_finished`` (share of course
        episodes that passed every course waypoint and finished; None without course
        episodes), ``failures`` (``"layout: reason"`` of each failed episode).
    """
    recs = list(records)
    n = len(recs)
    ok = [r for r in recs if r.get("success")]
    long = [r for r in ok if r.get("path_length_m", 0.0) >= LONG_PATH_M
            and r.get("time_to_goal_s")]
    path = float(sum(r.get("path_length_m", 0.0) for r in recs))
    hits = int(sum(r.get("wall_hits", 0) for r in recs))
    course = [r for r in recs if r.get("course_waypoints")]
    return {
        "episodes": n,
        "success_rate": float(np.mean([bool(r.get("success")) for r in recs])) if n else 0.0,
        "success_in_budget": float(np.mean([bool(r.get("in_budget")) for r in recs]))
        if n else 0.0,
        "falls": int(sum(r.get("falls", 0) for r in recs)),
        "holes": int(sum(r.get("holes", 0) for r in recs)),
        "wall_hits": hits,
        "hits_per_episode": hits / n if n else 0.0,
        "hits_per_m": hits / path if path > 0 else 0.0,
        "replans": int(sum(r.get("replans", 0) for r in recs)),
        "fallbacks": int(sum(r.get("fallbacks", 0) for r in recs)),
        "median_time_to_goal_s": _median(r.get("time_to_goal_s") for r in ok),
        "median_path_length_m": _median(r.get("path_length_m") for r in ok),
        "median_arrival_speed_mps": _median(r.get("arrival_speed_mps") for r in ok),
        "median_pace_mps": _median(r.get("pace_mps") for r in ok),
        "mean_speed_long_mps": (float(np.mean([r["path_length_m"] / r["time_to_goal_s"]
                                               for r in long])) if long else None),
        "long_episodes": len(long),
        "course_finished": (float(np.mean([bool(r.get("success")) and r.get("course_passed")
                                           == r.get("course_waypoints") for r in course]))
                            if course else None),
        "failures": [f"{r.get('layout', '?')}: {r.get('reason')}" for r in recs
                     if not r.get("success")],
    }


def paired_time_ratio(a: Sequence[dict], b: Sequence[dict]) -> tuple[float | None, int]:
    """Median time of ``a`` over median time of ``b`` on the episodes both finished (records
    matched by layout, seed and episode)."""
    key = lambda r: (r.get("layout"), r.get("seed"), r.get("episode"))  # noqa: E731
    times_b = {key(r): r["time_to_goal_s"] for r in b if r.get("success")}
    both = [(r["time_to_goal_s"], times_b[key(r)]) for r in a
            if r.get("success") and key(r) in times_b]
    if not both:
        return None, 0
    ta, tb = np.array(both).T
    return float(np.median(ta) / np.median(tb)), len(both)


# --------------------------------------------------------------------------- setups
@dataclass(frozen=True)
class Setup:
    """What runs: a low level behind a planner, on an env made with given arguments.

    Attributes:
        controller: a controller name (``controllers.available()``), a low-level object
            (``act(obs, target_xy)``), a whole policy (``act(obs)`` / SB3 ``predict``), or a
            callable ``env -> low level`` (built once per physics).
        planner: a planner name, or None for no plan (the flat baseline: straight at the goal;
            a whole policy never gets a plan).
        controller_params: keyword arguments of ``make_controller``.
        planner_params: keyword arguments of ``planners.build``.
        follow: keyword arguments of :class:`controllers.PlanFollower`.
        env: keyword arguments of ``gym.make("Labyrinth-v0", ...)`` (``max_tilt_deg``,
            ``ball``, ``perturb``, ``max_episode_steps``, ...).
        label: the name in tables (default ``"<controller> + <planner>"``).
        wrap: a function ``env -> env`` applied to every env made (e.g. a camera wrapper, so
            that the low level sees the ball through
            :class:`vision.wrapper.CameraObservation`), or None.
    """

    controller: Any = "cmpc"
    planner: str | None = "convex"
    controller_params: dict = field(default_factory=dict)
    planner_params: dict = field(default_factory=dict)
    follow: dict = field(default_factory=dict)
    env: dict = field(default_factory=dict)
    label: str | None = None
    wrap: Callable | None = None

    @property
    def name(self) -> str:
        if self.label:
            return self.label
        c = self.controller if isinstance(self.controller, str) else type(self.controller
                                                                           ).__name__
        return f"{c} + {self.planner or 'flat'}"

    def replace(self, **changes) -> Setup:
        return dataclasses.replace(self, **changes)


def as_setup(policy, planner: str | None = "convex") -> Setup:
    """A :class:`Setup` from a setup, a controller name or a policy object."""
    if isinstance(policy, Setup):
        return policy
    return Setup(controller=policy, planner=planner)


def _positional(fn) -> int:
    """Positional parameters of a bound method (0 when unknown)."""
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return 0
    return sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params)


def is_whole_policy(obj) -> bool:
    """Whether ``obj`` drives the ball itself (``act(obs)`` or ``predict``) rather than being a
    low level that heads for a target (``act(obs, target_xy)``)."""
    act = getattr(obj, "act", None)
    if callable(act):
        return _positional(act) < 2
    return callable(getattr(obj, "predict", None))


# --------------------------------------------------------------------------- layouts
def resolve_layouts(spec=None, family: str | None = None, quick: bool = False,
                    holdout: bool | None = None) -> list:
    """Mazes from a spec: a suite family (``"boards"``), a suite layout (``"boards/wooden"``),
    a built-in name, a layout file, a :class:`maze.Maze`, or a list of these.

    Args:
        spec: the layouts (None: ``family``, else every suite family).
        family: a suite family (the issue-style keyword; same as ``spec=family``).
        quick: a family's quick subset.
        holdout: for a family, only its held-out layouts (True), only the others (False), or
            all (None); layouts without the mark count as not held out.

    Raises:
        ValueError: an unknown name (the known families listed).
    """
    from maze import Maze, suite
    from maze.layout import load_maze

    if spec is None:
        spec = family if family is not None else suite.families()
    items = [spec] if isinstance(spec, str | os.PathLike | Maze) else list(spec)
    out = []
    for item in items:
        if isinstance(item, Maze):
            out.append(item)
        elif isinstance(item, str) and item in suite.families():
            mazes = suite.layouts(item, quick=quick)
            if holdout is not None:
                mazes = [m for m in mazes if bool(m.meta.get("holdout", False)) == holdout]
            out += mazes
        elif isinstance(item, str) and "/" in item and item.split("/")[0] in suite.families():
            out.append(suite.layout(item))
        elif isinstance(item, str | os.PathLike):
            try:
                out.append(load_maze(item))
            except Exception as exc:
                raise ValueError(f"unknown layout {str(item)!r}: not a suite family "
                                 f"({', '.join(suite.families())}), a suite layout, a built-in "
                                 f"name or a layout file ({exc})") from exc
        else:
            raise ValueError(f"a layout must be a name, a file or a Maze, got {item!r}")
    return out


def family_of(m) -> str:
    """The suite family of a layout (its ``meta``), else its name."""
    return str(m.meta.get("family") or m.name)


def episode_seed(seed: int, layout: str, episode: int) -> int:
    """The reset seed of one episode: a function of the run's seed, the layout's name and the
    episode's index only (the same in any order of layouts and setups)."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(layout.encode()), int(episode)])
    return int(ss.generate_state(1)[0])


def episode_options(env, maze, rng: np.random.Generator, random_start_goal: bool = False,
                    jitter: float = 0.0, course: bool = False) -> dict:
    """Start and goal of one episode, world metres.

    On a layout with a fixed start and goal (or a course run: the course's ends) the ball is
    put at the start (the nearest point where it fits) moved by up to ``jitter`` metres on each
    axis where it still fits, as a hand places it. Otherwise both are drawn with ``rng`` where
    the ball fits, the goal in the start's region.
    """
    base = env.unwrapped
    start_xy, goal_xy = maze.start_xy, maze.goal_xy
    if course and maze.course is not None:
        start_xy, goal_xy = maze.course[0], maze.course[-1]
    if not random_start_goal and start_xy is not None and goal_xy is not None:
        start = base.fit_point(start_xy)
        if jitter > 0:
            moved = start + rng.uniform(-jitter, jitter, size=2)
            if maze.fits(moved, base.place_clearance, base.place_hole_clearance):
                start = moved
        return {"start": start, "goal": base.fit_point(goal_xy)}
    start = base.free_point(rng)
    goal = start
    for _ in range(100):
        goal = base.free_point(rng, near=start)
        if np.linalg.norm(goal - start) > 2 * base.goal_tolerance:
            break
    return {"start": start, "goal": goal}


# --------------------------------------------------------------------------- running setups
@dataclass
class Evaluation:
    """The records of one setup over layouts and seeds, with summaries and intervals.

    Attributes:
        setup: the setup's name.
        records: one dict per episode (:func:`run_episode`'s keys plus ``setup``, ``layout``,
            ``family``, ``seed``, ``episode``, ``wall_s``).
        episodes: the :class:`Episode` objects, when kept (``keep_episodes=True``).
        controllers: the low levels built (name -> object), for their own statistics.
    """

    setup: str
    records: list[dict]
    episodes: list[Episode] = field(default_factory=list)
    controllers: dict = field(default_factory=dict)

    @property
    def summary(self) -> dict[str, Any]:
        return summarize(self.records)

    def by(self, key: str = "family") -> dict[str, dict]:
        """Summaries per value of a record key (``family``, ``layout``, ``seed``), in order of
        first appearance."""
        groups: dict[str, list[dict]] = {}
        for r in self.records:
            groups.setdefault(str(r.get(key)), []).append(r)
        return {k: summarize(v) for k, v in groups.items()}

    def where(self, **match) -> Evaluation:
        """The records whose keys equal the given values (e.g. ``family="hard"``)."""
        recs = [r for r in self.records if all(r.get(k) == v for k, v in match.items())]
        return Evaluation(self.setup, recs, controllers=self.controllers)

    def scores(self, metric: str = "success", stratum: str = "family") -> np.ndarray:
        """``(seeds, strata)`` matrix: per seed and stratum the mean of ``metric`` over its
        episodes (booleans as 0/1; None -- e.g. the time of an episode that did not finish --
        left out; a cell with no value is NaN)."""
        seeds = sorted({r.get("seed", 0) for r in self.records})
        strata = list(dict.fromkeys(str(r.get(stratum)) for r in self.records))
        m = np.full((len(seeds), len(strata)), np.nan)
        for i, s in enumerate(seeds):
            for j, t in enumerate(strata):
                vals = [float(r[metric]) for r in self.records if r.get("seed", 0) == s
                        and str(r.get(stratum)) == t and r.get(metric) is not None]
                if vals:
                    m[i, j] = float(np.mean(vals))
        return m

    def interval(self, metric: str = "success", stratum: str = "family",
                 statistic: Callable = stats.iqm, reps: int = stats.DEFAULT_REPS,
                 rng: np.random.Generator | int | None = 0) -> stats.Interval:
        """``statistic`` (IQM by default) of :meth:`scores` with its stratified-bootstrap 95 %
        interval across seeds (:func:`experiments.stats.interval`)."""
        return stats.interval(self.scores(metric, stratum), statistic, reps, rng=rng)


def _graph_key(setup: Setup, m) -> tuple:
    return (id(m), setup.planner, tuple(sorted((k, repr(v)) for k, v in
                                              setup.planner_params.items())))


def build_graph(planner: str, m, ball_radius: float, seed: int = 0, params: dict | None = None):
    """The planner's waypoint graph of ``m`` at the layout's clearances for the ball
    (:meth:`maze.Maze.clearances`), or the given ``clearance`` / ``hole_clearance``."""
    import planners

    p = dict(params or {})
    wall, hole = m.clearances(ball_radius)
    clearance = p.pop("clearance", None)
    hole_clearance = p.pop("hole_clearance", None)
    return planners.build(planner, m, clearance=wall if clearance is None else float(clearance),
                          hole_clearance=hole if hole_clearance is None else float(
                              hole_clearance), seed=seed, **p)


def _low_level(setup: Setup, env, cache: dict):
    """The setup's low level for ``env`` (built once per setup; later layouts only get their
    geometry)."""
    from controllers import make_controller

    key = "low"
    c = setup.controller
    if key not in cache:
        if isinstance(c, str):
            cache[key] = make_controller(c, env=env, **setup.controller_params)
        elif callable(c) and not hasattr(c, "act") and not hasattr(c, "predict"):
            cache[key] = c(env)
        else:
            cache[key] = c
    low = cache[key]
    if hasattr(low, "set_geometry"):
        low.set_geometry(env.unwrapped.maze.geometry)
    return low


def compare(setups: Sequence[Setup], layouts=None, family: str | None = None,
            seeds: Iterable[int] = (0,), episodes: int = 1, course: bool = False,
            quick: bool = False, holdout: bool | None = None, jitter: float = DEFAULT_JITTER,
            random_start_goal: bool = False, keep_episodes: bool = False,
            progress: Callable[[str], None] | None = None) -> dict[str, Evaluation]:
    """Run several setups on the same episodes: the same layouts, seeds and starts, and for
    setups with the same planner the same plan (built once per layout).

    Args:
        setups: the setups (names must differ).
        layouts: see :func:`resolve_layouts` (None with no ``family``: every suite family).
        family: a suite family.
        seeds: run seeds (each draws its own episodes).
        episodes: episodes per layout and seed.
        course: course runs: the ``course`` planner from the course's start to its end on
            layouts with a course (others are left out); the setups' planner is ignored.
        quick: a family's quick subset.
        holdout: see :func:`resolve_layouts`.
        jitter: a fixed start moves by up to this much on each axis, m.
        random_start_goal: draw start and goal over the free area instead.
        keep_episodes: keep the :class:`Episode` objects (trajectories, for pictures).
        progress: called with a line per layout (e.g. ``print``).

    Returns:
        ``{setup name: Evaluation}`` in the order given.
    """
    import gymnasium as gym

    import maze as _maze  # noqa: F401  (registers the env ids)
    from controllers import PlanFollower

    setups = list(setups)
    names = [s.name for s in setups]
    if len(set(names)) != len(names):
        raise ValueError(f"setups must have different names, got {names}")
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be non-negative integers, got {seeds}")
    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes!r}")
    mazes = resolve_layouts(layouts, family, quick, holdout)
    if course:
        mazes = [m for m in mazes if m.course is not None]
    results = {s.name: Evaluation(s.name, []) for s in setups}
    lows: dict[str, dict] = {s.name: {} for s in setups}
    for i, m in enumerate(mazes):
        graphs: dict[tuple, object] = {}
        status = []
        for setup in setups:
            res = results[setup.name]
            planner = "course" if course else setup.planner
            env = gym.make("Labyrinth-v0", maze=m, **setup.env)
            if setup.wrap is not None:
                env = setup.wrap(env)
            try:
                whole = not isinstance(setup.controller, str) and is_whole_policy(
                    setup.controller)
                graph, error = None, None
                if planner is not None and not whole:
                    key = _graph_key(setup.replace(planner=planner), m)
                    if key not in graphs:
                        try:
                            graphs[key] = (build_graph(planner, m,
                                                       env.unwrapped.board.ball.radius,
                                                       params=setup.planner_params), None)
                        except Exception as exc:  # a planner that cannot build: failed episodes
                            log.warning("%s on %s: the planner failed: %s", planner, m.name, exc)
                            graphs[key] = (None, exc)
                    graph, error = graphs[key]
                low = None
                if error is None:
                    try:
                        low = _low_level(setup, env, lows[setup.name])
                    except Exception as exc:  # a controller that cannot be built for this env
                        log.warning("%s on %s: the low level failed: %s", setup.name, m.name,
                                    exc)
                        error = exc
                res.controllers = {"low": lows[setup.name].get("low")}
                for seed in seeds:
                    for ep in range(int(episodes)):
                        rseed = episode_seed(seed, m.name, ep)
                        rng = np.random.default_rng(rseed)
                        t0 = time.perf_counter()
                        if error is not None:
                            epi = Episode({"success": False, "reason": f"{type(error).__name__}:"
                                                                       f" {error}",
                                           "falls": 0, "holes": 0, "wall_hits": 0,
                                           "path_length_m": 0.0, "in_budget": False},
                                          np.zeros((0, 2)), np.zeros(0))
                        else:
                            options = episode_options(env, m, rng, random_start_goal, jitter,
                                                      course)
                            driver = (PolicyDriver(low) if whole else PlanFollower(
                                maze=m, planner=graph, low=low, env=env, seed=seed,
                                **setup.follow))
                            epi = run_episode(env, driver, options, seed=rseed)
                        epi.record.update(setup=setup.name, layout=m.name, family=family_of(m),
                                          seed=seed, episode=ep,
                                          wall_s=time.perf_counter() - t0)
                        res.records.append(epi.record)
                        if keep_episodes:
                            res.episodes.append(epi)
            finally:
                env.close()
            done = [r for r in res.records if r["layout"] == m.name]
            status.append(f"{setup.name}: {sum(r['success'] for r in done)}/{len(done)}")
        if progress is not None:
            progress(f"  [{i + 1}/{len(mazes)}] {m.name}: " + ", ".join(status))
    return results


def evaluate(policy, layouts=None, family: str | None = None, seeds: Iterable[int] = (0,),
             episodes: int = 1, planner: str | None = "convex", **kwargs) -> Evaluation:
    """Score one policy (a :class:`Setup`, a controller name, a low level or a whole policy)
    on layouts and seeds; keyword arguments as :func:`compare`.

    Example::

        result = evaluate("cmpc", family="boards", seeds=range(5))
        print(result.interval("success").format(percent=True))
    """
    setup = as_setup(policy, planner)
    return compare([setup], layouts, family, seeds, episodes, **kwargs)[setup.name]


# --------------------------------------------------------------------------- printing
@dataclass(frozen=True)
class Target:
    """A benchmark target: what, whether it is met (None: not measurable here), the figure."""

    label: str
    ok: bool | None
    detail: str = ""


def report(targets: Sequence[Target], out: TextIO | None = None) -> int:
    """Print ``PASS``/``MISS``/``n/a`` lines; returns how many targets are met."""
    import sys

    stream = out if out is not None else sys.stdout
    for t in targets:
        tag = "n/a " if t.ok is None else "PASS" if t.ok else "MISS"
        stream.write(f"{tag}  {t.label}: {t.detail}\n")
    met = sum(1 for t in targets if t.ok)
    stream.write(f"{met}/{sum(1 for t in targets if t.ok is not None)} targets met\n")
    return met


def load() -> str:
    """The machine's load, for benchmark headers: ``load 1.0 / 0.9 / 0.8 on 2 cores``."""
    try:
        a, b, c = os.getloadavg()
    except OSError:  # pragma: no cover - no load average on this platform
        return "load unknown"
    return f"load {a:.1f} / {b:.1f} / {c:.1f} on {os.cpu_count()} cores"


def fmt(value, spec: str = ".2f") -> str:
    """A table cell: ``-`` for None or NaN."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


SUMMARY_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("episodes", "n", "d"), ("success_rate", "success", ".0%"),
    ("success_in_budget", "in 3s/m", ".0%"), ("falls", "falls", "d"),
    ("hits_per_m", "hits/m", ".1f"), ("median_time_to_goal_s", "med_t_s", ".2f"),
    ("median_pace_mps", "pace", ".3f"), ("mean_speed_long_mps", "v>1m", ".3f"),
    ("median_arrival_speed_mps", "arrival", ".3f"),
)


def table(rows: dict[str, dict], columns: Sequence[tuple[str, str, str]] = SUMMARY_COLUMNS,
          title: str | None = None, first: str = "setup") -> str:
    """A fixed-width table of summaries: one row per name, a column per ``(key, header,
    format)``."""
    width = max([len(first)] + [len(k) for k in rows]) + 1
    cells = [[fmt(r.get(k), f) for k, _, f in columns] for r in rows.values()]
    widths = [max(len(h), *(len(c[j]) for c in cells)) if cells else len(h)
              for j, (_, h, _) in enumerate(columns)]
    lines = [title] if title else []
    lines.append(f"  {first:<{width}}" + " ".join(f"{h:>{w}}" for (_, h, _), w in
                                                 zip(columns, widths, strict=True)))
    for name, c in zip(rows, cells, strict=True):
        lines.append(f"  {name:<{width}}" + " ".join(f"{v:>{w}}" for v, w in
                                                     zip(c, widths, strict=True)))
    return "\n".join(lines)
