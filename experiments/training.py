"""The training library behind ``python -m experiments.train``: a ``train`` config to objects.

From a composed ``train`` config (``configs/train.yaml`` with a ``task`` and an ``rl`` entry) it
builds the task's layouts (:func:`build_layouts`), its env and vector env (:func:`build_env`,
:func:`build_vector_env`), the keyword arguments of the agent, the replay buffer and the
training loop (:func:`agent_kwargs`, :func:`buffer_kwargs`, :func:`train_config`), checks the
options and the memory a training needs before anything is built (:func:`check_config`,
:func:`check_memory`), collects or reads the task's demonstrations (:func:`task_demos`) and runs
a whole training into a folder (:func:`run_training`). The command line is
:mod:`experiments.train`; benchmarks and tests build their envs and agents here.
"""

from __future__ import annotations

import functools
import inspect
import logging
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from experiments.config import ConfigError, boolean, integer
from experiments.io import check_writable, write_json
from maze.constants import MIN_WALL, STEEL_BALL_DIAMETER
from maze.wrappers import ActionRepeat, ChainedHops, MultiLayoutEnv
from rl.export import export_policy
from rl.train import final_evaluation

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------- config -> objects
def agent_steps(task: DictConfig) -> int:
    """Longest training episode in agent steps: ``max_episode_steps`` env steps per hop, times
    ``chain_hops``, over the action repeat."""
    env_steps = int(task.max_episode_steps) * int(task.get("chain_hops") or 1)
    return -(-env_steps // int(task.get("action_repeat") or 1))


BALL_DIAMETER = STEEL_BALL_DIAMETER  # m: the unit of corridor widths in task.lattices


# The groups of a task's layouts, in the order build_layouts gives them: each is the config
# section the layouts come from (a curriculum's stages weight these groups).
LAYOUT_GROUPS = ("layouts", "generated", "lattices", "boards", "courses", "tracking")


def build_layouts(task: DictConfig) -> list:
    """The task's layouts: built-in names (``layouts``), seeded 2 cm grids (``generated``),
    lattice mazes drawn at other cell sizes and corridor widths (``lattices``), metric
    boards with holes (``boards``), hard boards whose hops follow the plan of their course
    (``courses``, :func:`course_hops`) and hard boards whose episodes track the plan follower's
    timed line along that plan (``tracking``, :class:`rl.tracking.FollowerGoals`). None of them
    is a layout of the generalisation suite (``maze.suite``): give seeds it does not use (it
    uses 0 for grids, 1-6 for boards and 1-8 for hard boards)."""
    return [m for _, m in build_layout_groups(task)]


def build_layout_groups(task: DictConfig) -> list[tuple[str, Any]]:
    """The task's layouts as :func:`build_layouts` gives them, each with its group (the config
    section it comes from, one of ``LAYOUT_GROUPS``)."""
    from maze import Maze, generate
    from maze.generate import board

    out = [("layouts", Maze.named(str(name))) for name in task.get("layouts") or []]
    for spec in task.get("generated") or []:
        spec = _spec("task.generated", spec, {"kind", "size", "seed", "count"})
        for i in range(int(spec.get("count", 1))):
            size = int(spec["size"])
            out.append(("generated",
                        generate(str(spec["kind"]), size, size, seed=int(spec["seed"]) + i)))
    for spec in task.get("lattices") or []:
        out += [("lattices", m) for m in _lattice_layouts(
            _spec("task.lattices", spec, {"kind", "n", "seed", "count", "cells_mm",
                                          "corridors_d"}))]
    for spec in task.get("boards") or []:
        spec = _spec("task.boards", spec, {"seed", "count", "size", "holes"})
        for i in range(int(spec.get("count", 1))):
            holes = tuple(int(h) for h in spec.get("holes", (24, 48)))
            out.append(("boards", board(seed=int(spec["seed"]) + i,
                                        size=tuple(float(v) for v in spec["size"]),
                                        n_holes=holes)))
    for section in ("courses", "tracking"):
        if task.get(section) and str(task.get("env_id")) != "LabyrinthLocal-v0":
            raise ConfigError(f"task.{section}: hops along a course need env_id "
                              f"LabyrinthLocal-v0, not {task.get('env_id')}")
        known = {"seed", "count", "size"} | ({"stretch"} if section == "tracking" else set())
        for spec in task.get(section) or []:
            spec = _spec(f"task.{section}", spec, known)
            for i in range(int(spec.get("count", 1))):
                out.append((section, training_hard_board(
                    int(spec["seed"]) + i, tuple(float(v) for v in spec["size"]))))
    if not out:
        raise ConfigError("task: no layouts (give task.layouts, generated, lattices or boards)")
    return out


@functools.lru_cache(maxsize=32)
def training_hard_board(seed: int, size: tuple[float, float]):
    """The hard board of ``seed`` and ``size`` (:func:`maze.generate.hard_board`), made once
    per process (``task.courses`` and ``task.tracking``: every env of a run plays the same)."""
    from maze.generate import hard_board

    return hard_board(seed=seed, size=size)


_COURSE_PLANS: dict[tuple[str, tuple[float, float], float], dict[str, np.ndarray]] = {}
_COURSE_GRAPHS: dict[tuple[str, tuple[float, float]], Any] = {}
TRACK_STRETCH = 0.3  # m of plan a tracking episode follows (task.tracking[i].stretch)


def course_graph(maze):
    """The ``course`` planner of ``maze`` at the layout's clearances (built once per board and
    process)."""
    import planners

    key = (maze.name, tuple(maze.size_m))
    if key not in _COURSE_GRAPHS:
        wall, hole = maze.clearances(STEEL_BALL_DIAMETER / 2)
        _COURSE_GRAPHS[key] = planners.build("course", maze, clearance=wall,
                                             hole_clearance=hole, seed=0)
    return _COURSE_GRAPHS[key]


def course_hops(maze, max_tilt: float | None = None) -> dict[str, np.ndarray]:
    """The env keyword arguments that make hops follow ``maze``'s course (``task.courses``):
    ``hop_path``, the ``course`` planner's plan from the board's start through its course to its
    goal at the layout's clearances (what ``+planner=course`` follows), and ``hop_path_speed``,
    its speed profile under the plan follower's default top speed and acceleration share of the
    tilt (``controllers.PlanFollower``). Planned once per board and process.

    Args:
        maze: a layout with a course, a start and a goal.
        max_tilt: the env's largest tilt, radians (default the env's default).
    """
    from controllers import PlanFollower
    from maze.env import LabyrinthEnv
    from planners.profile import max_accel_for_tilt, speed_profile

    if max_tilt is None:
        max_tilt = math.radians(inspect.signature(LabyrinthEnv.__init__)
                                .parameters["max_tilt_deg"].default)
    key = (maze.name, tuple(maze.size_m), float(max_tilt))
    if key not in _COURSE_PLANS:
        path = np.asarray(course_graph(maze).plan(maze.start_xy, maze.goal_xy), dtype=float)
        follow = inspect.signature(PlanFollower.__init__).parameters
        accel = float(follow["accel_share"].default) * max_accel_for_tilt(float(max_tilt))
        profile = speed_profile(path, accel, float(follow["max_speed"].default))
        _COURSE_PLANS[key] = {"hop_path": path, "hop_path_speed": np.asarray(profile.v)}
    return {k: v.copy() for k, v in _COURSE_PLANS[key].items()}


def slot_layouts(groups: Sequence[str], slot: int, n_slots: int, by_group: bool = False
                 ) -> list[int]:
    """The indices of the layouts one of ``n_slots`` envs stepped together holds: every
    ``n_slots``-th from ``slot`` (all of them when there are no more layouts than envs). With
    ``by_group`` the groups are shared out each on its own, so every env holds at least one
    layout of every group (what a curriculum that weights groups needs)."""
    parts = ([[i for i, g in enumerate(groups) if g == name] for name in dict.fromkeys(groups)]
             if by_group else [list(range(len(groups)))])
    out: list[int] = []
    for part in parts:
        out += part[slot % n_slots::n_slots] if n_slots > 1 and len(part) > n_slots else part
    return sorted(out)


def _spec(section: str, spec, known: set[str]) -> dict:
    spec = dict(spec)
    unknown = set(spec) - known
    if unknown:
        raise ConfigError(f"{section}: unknown key(s) {sorted(unknown)}; known: "
                          f"{', '.join(sorted(known))}")
    return spec


def _lattice_layouts(spec: dict) -> list:
    """One carved lattice per seed drawn at every cell size and corridor width of ``spec``
    (corridors the whole number of cells nearest ``corridor_d`` ball diameters, never under
    1.1; walls the fewest cells that make 4 mm)."""
    from maze.generate import carve, lattice_maze

    out = []
    n = int(spec.get("n", 5))
    kind = str(spec.get("kind", "backtracker"))
    for i in range(int(spec.get("count", 1))):
        seed = int(spec["seed"]) + i
        lat = carve(kind, n, n, np.random.default_rng(seed))
        for cell_mm in spec["cells_mm"]:
            cell = float(cell_mm) / 1000.0
            for d in spec["corridors_d"]:
                width = max(1, round(float(d) * BALL_DIAMETER / cell))
                while width * cell < 1.1 * BALL_DIAMETER:
                    width += 1
                wall = max(1, math.ceil(MIN_WALL / cell - 1e-9))
                name = f"{kind}-n{n}-s{seed}-c{cell_mm:g}mm-w{float(d):g}d"
                out.append(lattice_maze(lat, width, wall, cell, name, {"train": True},
                                        centred=True))
    return out


def build_env(task: DictConfig, evaluation: bool = False, slot: int = 0, n_slots: int = 1
              ) -> gym.Env:
    """The task's env: its env id with ``task.env`` kwargs, over the task's layouts.

    Args:
        task: the ``task`` config.
        evaluation: the evaluation env: single hops, no ``chain_hops`` (the task as defined; a
            ``tracking`` board's episode follows its whole stretch in both).
        slot: with ``n_slots`` > 1, the env of one of several envs stepped together
            (:func:`build_vector_env`): it plays the layouts ``slot::n_slots`` (all of them
            when there are fewer layouts than slots), so the envs share the layouts out.
        n_slots: envs stepped together.
    """
    import maze as _maze  # noqa: F401  (registers the env ids)

    kwargs = _plain(task.get("env"))
    if kwargs.get("collision_penalty") or kwargs.get("success_speed") is not None:
        # Hindsight rewards are recomputed from goals alone (info={}), so a reward or success that
        # needs the step's info would differ between stored and relabelled transitions.
        raise ConfigError("task.env: collision_penalty and success_speed are not supported for "
                          "training with hindsight relabelling (rewards come from goals only)")
    hops = 1 if evaluation else int(task.get("chain_hops") or 1)
    kwargs["max_steps"] = int(task.max_episode_steps) * hops
    grouped = build_layout_groups(task)
    weights = task.get("weights")
    staged = not evaluation and task.get("curriculum") is not None  # (rl.curriculum)
    if n_slots > 1:
        keep = slot_layouts([g for g, _ in grouped], slot, n_slots, by_group=staged)
        grouped = [grouped[i] for i in keep]
        weights = [weights[i] for i in keep] if weights is not None else None
    tilt = kwargs.get("max_tilt_deg")
    # A tracking episode follows a whole stretch, in training and in evaluation alike.
    whole = int(task.max_episode_steps) * int(task.get("chain_hops") or 1)
    envs = [gym.make(str(task.env_id), maze=m,
                     **{**kwargs, **({"max_steps": whole} if g == "tracking" else {})},
                     **(course_hops(m, None if tilt is None else math.radians(float(tilt)))
                        if g in ("courses", "tracking") else {})).unwrapped
            for g, m in grouped]
    repeat = int(task.get("action_repeat") or 1)
    stretch = _tracking_stretches(task)
    for i, (g, m) in enumerate(grouped):
        if g == "tracking":  # episodes behind the plan follower (rl.tracking)
            from rl.tracking import FollowerGoals

            envs[i] = FollowerGoals(envs[i], course_graph(m), stretch[m.name], repeat, whole,
                                    boost=tracking_boost(task))
        elif hops > 1:
            envs[i] = ChainedHops(envs[i], hops, int(task.max_episode_steps))
    if staged:  # a curriculum sets the weights of groups: always a MultiLayoutEnv
        env = MultiLayoutEnv(envs, weights=weights, groups=[g for g, _ in grouped])
    else:
        env = envs[0] if len(envs) == 1 else MultiLayoutEnv(envs, weights=weights)
    env = ActionRepeat(env, repeat) if repeat > 1 else env
    spec = residual_spec(task)
    if spec is not None:  # the policy corrects a base low level (rl.residual)
        from rl.residual import ResidualAction

        env = ResidualAction(env, teacher_of(env, spec["base"], spec.get("params"), repeat),
                             float(spec["scale"]))
    return env


def _tracking_stretches(task: DictConfig) -> dict[str, float]:
    """The stretch (m) of each ``task.tracking`` board, by its name."""
    out = {}
    for spec in task.get("tracking") or []:
        stretch = float(spec.get("stretch", TRACK_STRETCH))
        if not (math.isfinite(stretch) and stretch > 0):
            raise ConfigError(f"task.tracking: stretch must be a positive number of metres, got "
                              f"{spec.get('stretch')!r}")
        size = tuple(float(v) for v in spec["size"])
        for i in range(int(spec.get("count", 1))):
            out[training_hard_board(int(spec["seed"]) + i, size).name] = stretch
    return out


TRACK_BOOST = 0.03  # m/s: a tracking reference starts this much faster than the ball


def tracking_boost(task: DictConfig) -> float:
    """``task.tracking_boost`` (m/s, default ``TRACK_BOOST``), checked."""
    boost = task.get("tracking_boost", TRACK_BOOST)
    if isinstance(boost, bool) or not isinstance(boost, int | float) or \
            not math.isfinite(boost) or boost <= 0:
        raise ConfigError(f"task.tracking_boost: must be a positive speed in m/s, got {boost!r}")
    return float(boost)


def goal_spec(task: DictConfig) -> dict | None:
    """What a tracking policy's checkpoint records of its goal (``{"ahead_steps": n, "boost":
    m/s}``: the action repeat and the reference's boost, :func:`controllers.ddpg.ahead_goal`)
    when the task has ``tracking`` boards; else None."""
    if not task.get("tracking"):
        return None
    return {"ahead_steps": int(task.get("action_repeat") or 1), "boost": tracking_boost(task)}


def residual_spec(task: DictConfig) -> dict | None:
    """``task.residual`` (``base``: a controller name, ``scale``, ``params``), or None."""
    spec = task.get("residual")
    if spec is None or not spec.get("base"):
        return None
    return _spec("task.residual", _plain(spec), {"base", "scale", "params"})


def teacher_of(env: gym.Env, name: str, params: dict | None, repeat: int,
               max_speed: float = 0.25, max_accel: float = 0.3):
    """A low level by name as a policy of the task's env (:class:`rl.demos.TeacherPolicy`)."""
    from controllers import make_controller
    from rl.demos import TeacherPolicy

    first = getattr(env.unwrapped, "envs", [env])[0]
    low = make_controller(str(name), env=first, **dict(params or {}))
    return TeacherPolicy(low, env, hold=repeat, max_speed=max_speed, max_accel=max_accel)


def _slot_env(task: dict, slot: int, n_slots: int) -> gym.Env:
    """One env of a vector env (module level, so an asynchronous vector env can pickle it)."""
    return build_env(OmegaConf.create(task), slot=slot, n_slots=n_slots)


def build_vector_env(task: DictConfig):
    """The task's training env: ``task.n_envs`` envs stepped together behind Gymnasium's vector
    API (``task.vector``: ``sync`` in this process, ``async`` one worker process per env,
    ``sharded`` one worker process per core with several envs each,
    :class:`rl.vector.ShardedVectorEnv`), or one env when ``task.n_envs`` is 1 (or absent)."""
    import functools

    from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

    n = int(task.get("n_envs") or 1)
    if n == 1:
        return build_env(task)
    mode = str(task.get("vector") or "sync")
    if mode not in ("sync", "async", "sharded"):
        raise ConfigError(f"task.vector: must be sync, async or sharded, got {mode!r}")
    plain = OmegaConf.to_container(task, resolve=True)
    fns = [functools.partial(_slot_env, plain, i, n) for i in range(n)]
    if mode == "sharded":  # a worker process per core, several envs each (rl.vector)
        from rl.vector import ShardedVectorEnv

        return ShardedVectorEnv(fns)
    if mode == "async":
        return AsyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP, context="spawn",
                              observation_mode="different")
    # "different": the envs play different layouts, so their observation bounds differ
    return SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP, observation_mode="different")


def _plain(node) -> dict:
    return {} if node is None else dict(OmegaConf.to_container(node, resolve=True))


def _checked(section: str, values: dict, fn, skip: Sequence[str]) -> dict:
    """``values`` if every key is a keyword of ``fn`` (minus ``skip``) and each value has the
    kind of its default (true / false, a finite number, a list of integers), else a
    ConfigError naming the option."""
    params = inspect.signature(fn).parameters
    known = sorted(k for k in params if k not in skip and k != "self")
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ConfigError(f"{section}: unknown option(s) {unknown}; known: {', '.join(known)}")
    for key, v in values.items():
        default = params[key].default
        where = f"{section}.{key}" if "/" not in section else key
        if isinstance(default, bool):
            ok, want = isinstance(v, bool), "true or false"
        elif isinstance(default, int | float):
            ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if ok and isinstance(default, int) and not isinstance(default, bool):
                ok = float(v).is_integer()
            want = "an integer" if isinstance(default, int) else "a finite number"
        elif isinstance(default, tuple):
            ok = isinstance(v, list | tuple) and len(v) > 0 and all(
                isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in v)
            want = "a list of positive integers"
        else:
            continue
        if not ok and not (v is None and "None" in str(params[key].annotation)):
            raise ConfigError(f"{where}: must be {want}, got {v!r}")
    return values


def check_config(cfg: DictConfig) -> None:
    """Checks the top-level options of a ``train`` config before anything is built.

    Raises:
        ConfigError: naming the option and the bad value.
    """
    integer(cfg, "seed", low=0, allow_none=True)
    integer(cfg, "num_threads", low=1, allow_none=True)
    boolean(cfg, "progress")
    integer(cfg, "final_eval_episodes", low=0)
    integer(cfg, "task.max_episode_steps", low=1)
    for key in ("task.action_repeat", "task.chain_hops", "task.n_envs"):
        integer(cfg, key, low=1, allow_none=True, default=None)
    for key, low in (("n_epochs", 1), ("n_cycles", 1), ("n_episodes_per_cycle", 1),
                     ("n_batches", 0), ("n_eval_episodes", 0)):
        integer(cfg, f"task.budget.{key}", low=low, default=None, allow_none=True)
    integer(cfg, "rl.schedule.batch_size", low=1, default=None, allow_none=True)
    curriculum_of(cfg.task)
    resume = cfg.get("resume")
    if resume is not None:
        path = Path(hydra.utils.to_absolute_path(str(resume)))
        if not path.is_file():
            raise ConfigError(f"resume: no checkpoint at {path} (give a run's "
                              f"checkpoints/last.pt)")
    init = cfg.get("init")
    if init is not None:
        path = Path(hydra.utils.to_absolute_path(str(init)))
        if not path.is_file():
            raise ConfigError(f"init: no policy checkpoint at {path}")
    export = cfg.get("export")
    if export is not None and not str(export).endswith(".pt"):
        raise ConfigError(f"export: must be a .pt file path, got {export!r}")
    if export is not None:  # a folder that cannot be written fails now, not after training
        try:
            check_writable(hydra.utils.to_absolute_path(str(export)), "export")
        except OSError as err:
            raise ConfigError(str(err)) from err


CURRICULUM_KEYS = ("weights", "goal", "advance_at")


def curriculum_of(task: DictConfig):
    """The :class:`rl.Curriculum` of ``task.curriculum`` (None when null), checked.

    ``task.curriculum`` is a list of stages, from open hops to the hard boards, each
    ``{weights: {group: w, ...}, goal: {...}, advance_at: success}``: ``weights`` the relative
    frequency of each group of the task's layouts (``LAYOUT_GROUPS``: ``layouts``,
    ``generated``, ``lattices``, ``boards``; groups not named are not played), ``goal``
    (optional) how hops are drawn in the stage (``min_goal_dist``, ``max_goal_dist`` in m,
    ``goal_speed`` ``[low, high]`` in m/s, ``moving_goal_share``; what it does not name is as in
    ``task.env``), ``advance_at`` the evaluation success in ``[0, 1]`` at which the next stage
    begins (the last stage may omit it).

    Raises:
        ConfigError: naming the stage (``task.curriculum[i]``) and the key.
    """
    from maze.env import HOP_KEYS, LabyrinthLocalEnv, hop_ranges
    from rl import Curriculum, Stage

    spec = task.get("curriculum")
    if spec is None:
        return None
    stages = OmegaConf.to_container(spec, resolve=True) if OmegaConf.is_config(spec) else spec
    if not isinstance(stages, list) or not stages:
        raise ConfigError(f"task.curriculum: must be a list of stages ({{weights: {{group: w}}, "
                          f"goal: {{...}}, advance_at: success}}) or null, got {stages!r}")
    present = {g for g in LAYOUT_GROUPS if task.get(g)}
    local = str(task.get("env_id")) == "LabyrinthLocal-v0"
    env = _plain(task.get("env"))
    params = inspect.signature(LabyrinthLocalEnv.__init__).parameters
    defaults = {k: env.get(k, params[k].default) for k in HOP_KEYS}
    out = []
    for i, stage in enumerate(stages):
        where = f"task.curriculum[{i}]"
        if not isinstance(stage, dict):
            raise ConfigError(f"{where}: must be a mapping of {', '.join(CURRICULUM_KEYS)}, got "
                              f"{stage!r}")
        unknown = sorted(set(stage) - set(CURRICULUM_KEYS))
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {unknown}; known: "
                              f"{', '.join(CURRICULUM_KEYS)}")
        weights = stage.get("weights")
        if not isinstance(weights, dict) or not weights:
            raise ConfigError(f"{where}.weights: must map groups ({', '.join(LAYOUT_GROUPS)}) to "
                              f"weights, got {weights!r}")
        for group, w in weights.items():
            if group not in LAYOUT_GROUPS:
                raise ConfigError(f"{where}.weights.{group}: unknown group; groups: "
                                  f"{', '.join(LAYOUT_GROUPS)}")
            if isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w):
                raise ConfigError(f"{where}.weights.{group}: must be a finite number, got {w!r}")
            if w < 0:
                raise ConfigError(f"{where}.weights.{group}: must be >= 0, got {w!r}")
            if w > 0 and group not in present:
                raise ConfigError(f"{where}.weights.{group}: the task has no layouts in this "
                                  f"group (task.{group} is empty)")
        if sum(weights.values()) <= 0:
            raise ConfigError(f"{where}.weights: all weights are 0 ({weights}); give a group a "
                              f"positive weight")
        advance = stage.get("advance_at")
        if advance is None and i < len(stages) - 1:
            raise ConfigError(f"{where}.advance_at: needed (only the last stage may omit it)")
        if advance is not None and (isinstance(advance, bool)
                                    or not isinstance(advance, int | float)
                                    or not 0.0 <= advance <= 1.0):
            raise ConfigError(f"{where}.advance_at: must be a success rate in [0, 1], got "
                              f"{advance!r}")
        goal = stage.get("goal") or {}
        if not isinstance(goal, dict):
            raise ConfigError(f"{where}.goal: must be a mapping, got {goal!r}")
        for key in goal:
            if key not in HOP_KEYS:
                raise ConfigError(f"{where}.goal.{key}: unknown key; known: "
                                  f"{', '.join(HOP_KEYS)}")
        if goal and not local:
            raise ConfigError(f"{where}.goal: hop settings need env_id LabyrinthLocal-v0, not "
                              f"{task.get('env_id')}")
        hops = {}
        if local:
            try:
                lo, hi, speed, share = hop_ranges(**{**defaults, **goal})
            except ValueError as err:
                raise ConfigError(f"{where}.goal: {err}") from err
            hops = {"min_goal_dist": lo, "max_goal_dist": hi, "goal_speed": speed,
                    "moving_goal_share": share}
        out.append(Stage({g: float(w) for g, w in weights.items()}, hops,
                         None if advance is None else float(advance)))
    return Curriculum(out)


def agent_kwargs(rl: DictConfig) -> dict[str, Any]:
    """Keyword arguments of :class:`rl.DDPG` from the ``rl.agent`` section."""
    from rl import DDPG

    kw = _checked("rl.agent", _plain(rl.agent), DDPG.__init__,
                  ("obs_dim", "goal_dim", "action_dim", "rng"))
    if "hidden_sizes" in kw:
        kw["hidden_sizes"] = tuple(int(h) for h in kw["hidden_sizes"])
    return kw


def buffer_kwargs(rl: DictConfig) -> tuple[int, dict[str, Any]]:
    """``(capacity, kwargs)`` of :class:`rl.HerReplayBuffer` from the ``rl.replay`` section."""
    from rl import HerReplayBuffer

    kw = _checked("rl.replay", _plain(rl.replay), HerReplayBuffer.__init__,
                  ("max_episode_steps", "obs_dim", "goal_dim", "action_dim", "compute_reward",
                   "rng"))
    if "capacity" not in kw:
        raise ConfigError("rl.replay.capacity (episodes) is required")
    return int(kw.pop("capacity")), kw


def train_config(cfg: DictConfig):
    """The :class:`rl.TrainConfig` of a composed ``train`` config."""
    from rl import TrainConfig

    values = {**_plain(cfg.task.budget), **_plain(cfg.rl.schedule)}
    values.update(seed=cfg.seed, num_threads=cfg.num_threads, progress=bool(cfg.progress))
    _checked("task.budget / rl.schedule", values, TrainConfig, ())
    try:
        return TrainConfig(**values)
    except ValueError as err:
        raise ConfigError(f"task.budget / rl.schedule: {err}") from err


# --------------------------------------------------------------------------- memory
def _memory_now() -> tuple[int, int]:
    """``(virtual, resident)`` bytes of this process (Linux ``/proc/self/statm``; 0, 0
    elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            vm, rss = f.read().split()[:2]
    except OSError:
        return 0, 0
    page = os.sysconf("SC_PAGE_SIZE")
    return int(vm) * page, int(rss) * page


def memory_available() -> list[tuple[str, str, int]]:
    """The limits a process's memory meets now, as ``(kind, name, bytes left)``: ``kind`` is
    ``"virtual"`` (address-space limits, compared with virtual size) or ``"resident"``
    (physical memory: the memory cgroup's limit, the machine's available memory)."""
    import resource

    vm, _ = _memory_now()
    out = []
    for name, which in (("RLIMIT_AS (ulimit -v)", resource.RLIMIT_AS),
                        ("RLIMIT_DATA (ulimit -d)", resource.RLIMIT_DATA)):
        soft = resource.getrlimit(which)[0]
        if soft != resource.RLIM_INFINITY:
            out.append(("virtual", name, soft - vm))
    for limit_file, usage_file in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                                   ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                    "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            limit = Path(limit_file).read_text().strip()
            usage = int(Path(usage_file).read_text().strip())
        except (OSError, ValueError):
            continue
        if limit.isdigit() and int(limit) < 1 << 60:
            out.append(("resident", "the memory cgroup's limit", int(limit) - usage))
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                out.append(("resident", "the machine's available memory",
                            int(line.split()[1]) * 1024))
    except (OSError, ValueError, IndexError):
        pass
    return out


def check_memory(task: DictConfig, eval_env_bytes: tuple[int, int], replay_bytes: int,
                 worker_bytes: tuple[int, int]) -> dict[str, float]:
    """Refuses a training whose envs and replay buffer would not fit in memory, before they are
    built (PyBullet aborts the process, without a Python exception, when an allocation fails).

    The training envs' memory is estimated from the evaluation env's (built first, over all of
    the task's layouts): each of the ``task.n_envs`` envs holds its share of the layouts, and
    with ``task.vector=async`` each runs in a worker process that also imports this package.

    Args:
        task: the ``task`` config.
        eval_env_bytes: ``(virtual, resident)`` growth of this process while the evaluation env
            was built.
        replay_bytes: the replay buffer's arrays.
        worker_bytes: ``(virtual, resident)`` of a process with this package imported.

    Returns:
        The estimate: ``envs_mb``, ``replay_mb``, ``total_mb`` (resident) and
        ``total_virtual_mb``.

    Raises:
        ConfigError: naming ``task.n_envs``, the estimate and the limit it exceeds.
    """
    n = int(task.get("n_envs") or 1)
    groups = [g for g, _ in build_layout_groups(task)]
    n_layouts = max(len(groups), 1)
    staged = task.get("curriculum") is not None
    shares = sum(len(slot_layouts(groups, i, n, by_group=staged)) for i in range(n)) / n_layouts
    workers = n if n > 1 and str(task.get("vector") or "sync") == "async" else 0
    need = {kind: shares * eval_env_bytes[k] + workers * worker_bytes[k] + replay_bytes
            for k, kind in enumerate(("virtual", "resident"))}
    mb = 2.0 ** 20
    estimate = {"envs_mb": (need["resident"] - replay_bytes) / mb, "replay_mb": replay_bytes / mb,
                "total_mb": need["resident"] / mb, "total_virtual_mb": need["virtual"] / mb}
    for kind, name, left in memory_available():
        if need[kind] > 0.9 * left:
            per_env = eval_env_bytes[1 if kind == "resident" else 0] * (shares / n) / mb
            raise ConfigError(
                f"task.n_envs={n}: the training needs about {need[kind] / 2**30:.1f} GB "
                f"{'of address space' if kind == 'virtual' else 'of memory'} ({n} envs of "
                f"about {per_env:.0f} MB each, measured on the evaluation env"
                + (f", {workers} worker processes" if workers else "")
                + f", and a replay buffer of {replay_bytes / mb:.0f} MB), but {name} leaves "
                f"{max(left, 0) / 2**30:.1f} GB; lower task.n_envs or rl.replay.capacity")
    return estimate


def replay_bytes(capacity: int, max_episode_steps: int, dims: tuple[int, int, int]) -> int:
    """Bytes of a :class:`rl.HerReplayBuffer`'s arrays (float32 observations, goals, actions and
    rewards, bool flags)."""
    obs, goal, action = dims
    T = int(max_episode_steps)
    per_episode = 4 * ((T + 1) * (obs + goal) + T * (goal + action + 1)) + T + 8
    return int(capacity) * per_episode


# --------------------------------------------------------------------------- the run
def run_training(cfg: DictConfig, out_dir: str | Path, command: str | None = None
                 ) -> dict[str, Any]:
    """Trains as ``cfg`` says; writes events, checkpoints and ``result.json`` into ``out_dir``.

    Args:
        cfg: a composed ``train`` config.
        out_dir: the run directory.
        command: the command line that started the run (recorded in ``result.json``).

    Returns:
        The ``result.json`` content.
    """
    import torch

    from rl import DDPG, make_agent_and_buffer, train

    check_config(cfg)
    config = train_config(cfg)
    curriculum = curriculum_of(cfg.task)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    agent_kw = agent_kwargs(cfg.rl)
    capacity, replay_kw = buffer_kwargs(cfg.rl)
    T = agent_steps(cfg.task)
    before = _memory_now()
    eval_env = build_env(cfg.task, evaluation=True)
    grown = tuple(max(a - b, 0) for a, b in zip(_memory_now(), before, strict=True))
    try:
        from rl.train import env_dims

        memory = check_memory(cfg.task, grown, replay_bytes(capacity, T, env_dims(eval_env)),
                              before)
        log.info("memory estimate: %.0f MB (envs %.0f MB, replay %.0f MB)",
                 memory["total_mb"], memory["envs_mb"], memory["replay_mb"])
        env = build_vector_env(cfg.task)
    except BaseException:
        eval_env.close()
        raise
    try:
        seed = int(cfg.seed) if cfg.seed is not None else None
        agent, buffer = make_agent_and_buffer(env, seed, capacity=capacity, max_episode_steps=T,
                                              agent_kwargs=agent_kw, buffer_kwargs=replay_kw)
        init = cfg.get("init")
        if init and not cfg.get("resume"):
            # Fine-tuning: start from a policy's networks and normalisers (shapes checked).
            init_path = Path(hydra.utils.to_absolute_path(str(init)))
            agent.load(init_path)  # (its noise generator's state too: deterministic)
            log.info("starting from the policy %s", init_path)
        resume = cfg.get("resume")
        if resume:
            resume = hydra.utils.to_absolute_path(str(resume))
        t0, c0 = time.perf_counter(), time.process_time()
        demo_buffer, demo_info = task_demos(cfg, agent, buffer, replay_kw, T, out)
        from experiments.tensorboard import run_name

        tb_dir = out / "tb" / run_name(cfg)
        result = train(env, agent, buffer, config, eval_env=eval_env, log_dir=tb_dir,
                       checkpoint_dir=out / "checkpoints", resume=resume,
                       demo_buffer=demo_buffer, curriculum=curriculum)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        n_final = int(cfg.final_eval_episodes)
        final = None
        if result.best_checkpoint is not None and result.best_checkpoint.is_file() and n_final:
            threads = torch.get_num_threads()
            if config.num_threads is not None:
                torch.set_num_threads(config.num_threads)
            best = DDPG.from_checkpoint(result.best_checkpoint, rng=np.random.default_rng(0))
            final = final_evaluation(best, eval_env, n_final, T, seed=(seed or 0) + 1000,
                                     progress=config.progress)
            torch.set_num_threads(threads)
    finally:
        env.close()
        eval_env.close()
    per_epoch = config.n_cycles * config.n_episodes_per_cycle
    info = {
        "task": str(cfg.task.name),
        "command": command,
        "config": OmegaConf.to_container(cfg, resolve=True),
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "demos": demo_info,
        "resumed_from": resume or None,
        "init_from": str(cfg.get("init")) if cfg.get("init") else None,
        "epochs_trained": result.epochs_trained,
        "budget_spent": result.budget_spent,
        "action_repeat": int(cfg.task.get("action_repeat") or 1),
        "total_agent_steps": result.total_env_steps,
        "total_episodes": result.total_episodes,
        "success_per_epoch": [
            {"epoch": i + 1, "episodes": (i + 1) * per_epoch, "success_rate": s}
            for i, s in enumerate(result.success_history)
        ],
        "best_success": result.best_success,
        "episodes_to_90": next((r["episodes"] for r in _curve(result, per_epoch)
                                if r["success_rate"] >= 0.9), None),
        "final_evaluation": final,
        "curriculum": _curriculum_record(curriculum, len(result.success_history)),
        "agent": agent.config(),
        "replay": buffer.config(),
        "machine": {"python": sys.version.split()[0], "torch": torch.__version__,
                    "platform": platform.platform(), "torch_threads": config.num_threads},
    }
    from experiments.tensorboard import hparams, write_hparams

    write_hparams(tb_dir, hparams(cfg), {
        "best_success": result.best_success, "total_agent_steps": result.total_env_steps,
        "wall_time_s": wall, **({"final_success": final["success_rate"]} if final else {})})
    if cfg.get("export"):
        path = Path(hydra.utils.to_absolute_path(str(cfg.export)))
        best = result.best_checkpoint
        if best is not None and best.is_file():
            export_policy(best, path, info,
                          action_repeat=int(cfg.task.get("action_repeat") or 1),
                          residual=residual_spec(cfg.task), goal=goal_spec(cfg.task))
            info["exported_to"] = str(path)
            log.info("exported the best policy to %s%s", path, "" if final is not None else
                     " (final_eval_episodes=0: its .json has no final evaluation)")
        else:
            info["export_skipped"] = f"export={path}: skipped, the run has no best.pt"
            log.warning("%s", info["export_skipped"])
    # result.json last: a run folder with it is a finished run.
    write_json(out / "result.json", info)
    return info


DEMO_KEYS = {"file", "episodes", "teacher", "teacher_params", "successes_only", "seed",
             "max_speed", "max_accel"}


def task_demos(cfg: DictConfig, agent, buffer, replay_kw: dict, max_steps: int, out: Path):
    """The demonstration buffer of ``task.demos`` (None without): the file's episodes when it
    exists (refused by name when it does not fit the task's env), else the teacher's episodes on
    the task's own training env, saved to the file first (delete it to collect anew, e.g. from a
    better teacher).

    ``task.demos``: ``file`` (a ``.npz``; null: ``<run>/demos.npz``), ``episodes``, ``teacher``
    (a controller name, default ``cmpc``), ``teacher_params``, ``successes_only``, ``seed``,
    ``max_speed`` / ``max_accel`` (the teacher's reference to each hop's goal).

    Returns:
        ``(buffer or None, record for result.json)``.
    """
    from rl import HerReplayBuffer
    from rl.demos import boards_of, collect_demos, fill_buffer, load_demos, save_demos

    spec = cfg.task.get("demos")
    if spec is None or not spec.get("episodes"):
        return None, None
    spec = _spec("task.demos", _plain(spec), DEMO_KEYS)
    path = Path(hydra.utils.to_absolute_path(str(spec["file"]))) if spec.get("file") else \
        out / "demos.npz"
    env = build_env(cfg.task)
    try:
        layout = env.unwrapped.obs_layout
        boards = boards_of(env)
        repeat = int(cfg.task.get("action_repeat") or 1)
        dims = dict(obs_layout=layout, goal_dim=agent.goal_dim, action_dim=agent.action_dim,
                    action_repeat=repeat)
        c0, t0 = time.process_time(), time.perf_counter()
        if path.is_file():
            meta, episodes = load_demos(path, boards=boards, **dims)
            record = {"file": str(path), "collected": False, **meta.get("extra", {})}
        else:
            name = str(spec.get("teacher", "cmpc"))
            teacher = teacher_of(env, name, spec.get("teacher_params"), repeat,
                                 float(spec.get("max_speed", 0.25)),
                                 float(spec.get("max_accel", 0.3)))
            episodes, stats = collect_demos(env, teacher, int(spec["episodes"]), max_steps,
                                            seed=int(spec.get("seed", 10_000)),
                                            successes_only=bool(spec.get("successes_only",
                                                                         False)))
            extra = {"teacher_success": stats["success_rate"], "played": stats["played"],
                     "collect_cpu_s": time.process_time() - c0,
                     "collect_wall_s": time.perf_counter() - t0}
            save_demos(path, episodes, boards=boards, teacher=name, extra=extra, **dims)
            record = {"file": str(path), "collected": True, **extra}
    finally:
        env.close()
    demo_buffer = HerReplayBuffer(len(episodes), max_steps, agent.obs_dim, agent.goal_dim,
                                  agent.action_dim, buffer.compute_reward,
                                  rng=np.random.default_rng([int(cfg.seed or 0), 17]),
                                  **replay_kw)
    record["transitions"] = fill_buffer(demo_buffer, agent, episodes)
    record["episodes"] = len(episodes)
    log.info("demonstrations: %d episodes, %d transitions from %s", len(episodes),
             record["transitions"], path)
    return demo_buffer, record


def _curriculum_record(curriculum, n_epochs: int) -> dict | None:
    """What ``result.json`` says of a curriculum: its stages, the epoch (from 1) each stage
    that trained began with, the stage of every epoch and the stage a resumed run goes on in."""
    if curriculum is None:
        return None
    return {
        "stages": [{"weights": dict(s.weights), "goal": {k: list(v) if isinstance(v, tuple)
                                                         else v for k, v in s.hops.items()},
                    "advance_at": s.advance_at} for s in curriculum.stages],
        "stage_began": [e for e in curriculum.began if e <= n_epochs],
        "stage_per_epoch": [curriculum.stage_of(e) for e in range(1, n_epochs + 1)],
        "next_stage": curriculum.stage,
    }


def _curve(result, per_epoch: int) -> list[dict]:
    return [{"episodes": (i + 1) * per_epoch, "success_rate": s}
            for i, s in enumerate(result.success_history)]


