"""Robustness benchmark: ``python -m experiments.bench robustness [--json FILE] [-k TEXT]``.

A table of bad inputs across layouts, boards, env arguments, planners, controllers, checkpoints
and command-line overrides. Each case is a small callable that must raise an exception whose
message names the problem (a substring per case: the argument, the value, the file), or, for a
few inputs that are fine to accept (a layout name where a Maze is expected), must return a
right result. Every case runs in a process of its own (forked from this one, so the imports are
paid once), so a case that kills the process (a signal, an abort, an exit from C code) is seen
and counted instead of ending the benchmark.

Printed per category and overall: cases, process kills, silent wrong results (no error where
one was due, or a wrong result), errors that name the problem (%; an error that prints a number
as ``np.float64(...)`` does not count). Targets: at least 170 cases,
0 kills, 0 silent, 100 % named.

The categories ``faults``, ``concurrency`` and ``caches`` (:mod:`experiments.faults`) kill
real runs and trainings at every write point, fill the disk at each write, start runs in the
same second and damage caches; ``--markdown docs/robustness.md`` writes the table's page.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import re
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CATEGORIES = ("layouts", "boards", "env arguments", "planners", "controllers", "checkpoints",
              "CLI overrides", "files", "caches", "faults", "concurrency")
# Cases of these categories run real entry points against references measured once, before the
# cases are forked (experiments.faults).
NEEDS_REFERENCES = ("faults", "concurrency")
TIMEOUT_S = 60.0  # a case still running after this counts as a kill (a hang)


@dataclass(frozen=True)
class Case:
    """One bad input.

    Attributes:
        category: one of :data:`CATEGORIES`.
        name: what is tried, as a user would type it.
        run: ``run(tmp_dir)``; must raise (or, with ``accept``, return a result).
        names: substrings (case-insensitive) the error message must all contain.
        accept: for inputs that are fine to accept: a check of the returned value.
        check: an extra check after the run, ``check(tmp_dir) -> problem or None`` (e.g. no
            metrics.json left behind).
        timeout: seconds before a still-running case counts as a kill (a hang).
    """

    category: str
    name: str
    run: Callable[[Path], Any]
    names: tuple[str, ...] = ()
    accept: Callable[[Any], bool] | None = None
    check: Callable[[Path], str | None] | None = None
    timeout: float = TIMEOUT_S


@dataclass
class Outcome:
    """What a case did: ``named``, ``unnamed``, ``silent``, ``kill`` or ``accepted``."""

    case: Case
    kind: str
    detail: str = ""
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.kind in ("named", "accepted")


# ------------------------------------------------------------------------------ helpers
def _maze(text: str = "#####\n#S.G#\n#####\n"):
    from maze import Maze

    return Maze.from_ascii(text)


def _env(**kwargs):
    import gymnasium as gym

    import maze  # noqa: F401

    return gym.make("Labyrinth-v0", **{"maze": "open", **kwargs})


def _step_env(**kwargs):
    """Make an env with ``kwargs``, take one step and return what a user would look at."""
    import numpy as np

    env = _env(**kwargs)
    try:
        env.reset(seed=0)
        _, reward, _, _, info = env.step(np.zeros(2, np.float32))
        if not np.isfinite(reward):
            return ("nan reward", reward)
        return ("stepped", reward, info.get("is_success"))
    finally:
        env.close()


def _render(**kwargs):
    env = _env(render_mode="rgb_array", **kwargs)
    try:
        env.reset(seed=0)
        frame = env.render()
        return ("rendered", getattr(frame, "shape", None))
    finally:
        env.close()


def _closed_env_then(action: str):
    import numpy as np

    env = _env()
    env.reset(seed=0)
    env.close()
    if action == "step":
        return env.step(np.zeros(2, np.float32))
    return env.reset(seed=0)


def _board(**kwargs):
    from maze.board import Board

    b = Board(_maze(), **kwargs)
    b.close()
    return b


def _graph(name: str = "convex", layout: str = "open", **kwargs):
    import planners

    return planners.build(name, layout, **kwargs)


def _controller(name: str, **kwargs):
    from controllers import make_controller

    return make_controller(name, **kwargs)


def _policy(tmp: Path, obs_dim: int = 16, name: str = "p.pt") -> Path:
    import numpy as np

    from rl import DDPG

    path = tmp / name
    DDPG(obs_dim, 2, 2, hidden_sizes=(8, 8), rng=np.random.default_rng(0)).save(path)
    return path


def _damaged(tmp: Path, how: str) -> Path:
    import numpy as np
    import torch

    from rl import DDPG

    path = _policy(tmp)
    raw = bytearray(path.read_bytes())
    if how == "flip200":
        for p in np.random.default_rng(0).choice(len(raw), size=200, replace=False):
            raw[p] ^= 0xFF
    elif how == "truncate":
        raw = raw[: len(raw) // 2]
    elif how == "empty":
        raw = bytearray()
    elif how == "text":
        raw = bytearray(b"not a checkpoint\n")
    elif how == "weight":
        payload = torch.load(path, weights_only=True)
        payload["agent"]["actor"]["net.0.weight"][0, 0] += 0.5
        torch.save(payload, path)
        return path
    elif how == "noconfig":
        payload = torch.load(path, weights_only=True)
        body = {k: v for k, v in payload.items() if k not in ("checksum", "config")}
        DDPG.write_payload(path, body)
        return path
    elif how == "otherformat":
        torch.save({"format": "something-else", "version": 2}, path)
        return path
    elif how == "version":
        payload = torch.load(path, weights_only=True)
        body = {k: v for k, v in payload.items() if k != "checksum"}
        torch.save({**body, "version": 99}, path)
        return path
    elif how == "pickle":
        import pickle

        class Evil:
            def __reduce__(self):
                return (os.system, ("echo owned",))

        path.write_bytes(pickle.dumps(Evil()))
        return path
    path.write_bytes(bytes(raw))
    return path


def _load(path: Path):
    from rl import DDPG

    return DDPG.from_checkpoint(path)


def _follower(**kwargs):
    from controllers import PlanFollower
    from maze import Maze

    return PlanFollower(maze=Maze.named("open"), **kwargs)


class _ActOnly:
    """An external policy without physics or dt."""

    def reset(self, obs):
        pass

    def act(self, obs, target_xy):
        import numpy as np

        return np.zeros(2, np.float32)


def _cli(module: str, *overrides: str, multirun: bool = False) -> Callable[[Path], Any]:
    """A command line of an entry point, run in this (forked) process with its output dir."""

    def run(tmp: Path):
        import importlib

        entry = importlib.import_module(module)
        out = tmp / "out"
        args = ["-m"] if multirun else []
        args += [*overrides, f"hydra.{'sweep' if multirun else 'run'}.dir={out}"]
        if module == "experiments.run":
            args += ["progress=false"]
        sys.argv = [str(entry.__file__), *args]  # as `python -m` sets it
        # Hydra finds the config folder from the entry's file, as when it runs as __main__.
        os.environ["HYDRA_MAIN_MODULE"] = "__main__"
        entry.main()  # Hydra prints an error and exits 1 (SystemExit) on a bad input
        return "exited normally"

    return run


def _no_metrics(tmp: Path) -> str | None:
    left = list((tmp / "out").rglob("metrics.json")) if (tmp / "out").exists() else []
    return f"left {left[0]} behind" if left else None


def _graph_ok(g) -> bool:
    return len(g.nodes) > 0 and len(g.edges) > 0


# ------------------------------------------------------------------------------ the table
def cases() -> list[Case]:
    """The table of bad inputs."""
    import numpy as np

    from maze import Maze

    L, B, E, P, C, K, X = CATEGORIES[:7]
    obj_array = np.array([[0, None]], dtype=object)
    out: list[Case] = [
        # ---- layouts (maze/layout.py)
        Case(L, "Maze.from_array([[0, 1], [0]])", lambda t: Maze.from_array([[0, 1], [0]]),
             ("row",)),
        Case(L, "Maze.from_array(object array with None)",
             lambda t: Maze.from_array(obj_array), ("walls", "None")),
        Case(L, "Maze.from_array(3-D array)", lambda t: Maze.from_array(np.zeros((2, 3, 4))),
             ("2",)),
        Case(L, "Maze.from_array(cell_size=0)",
             lambda t: Maze.from_array(np.zeros((3, 3)), cell_size=0), ("cell_size",)),
        Case(L, "Maze.from_array(cell_size=nan)",
             lambda t: Maze.from_array(np.zeros((3, 3)), cell_size=float("nan")),
             ("cell_size",)),
        Case(L, "Maze.from_array(start off the grid)",
             lambda t: Maze.from_array(np.zeros((3, 3)), start=(7, 7)), ("start",)),
        Case(L, "Maze.from_ascii('') (empty)", lambda t: Maze.from_ascii(""), ("rows",)),
        Case(L, "Maze.from_ascii with an unknown character",
             lambda t: Maze.from_ascii("#####\n#SXG#\n#####\n"), ("'X'", "column")),
        Case(L, "Maze.from_ascii with two starts",
             lambda t: Maze.from_ascii("#####\n#SSG#\n#####\n"), ("start",)),
        Case(L, "Maze.from_file(missing file)",
             lambda t: Maze.from_file(t / "nope.txt"), ("nope.txt",)),
        Case(L, "Maze.from_file(.bmp)", lambda t: (t / "a.bmp").write_text("x")
             and Maze.from_file(t / "a.bmp"), (".bmp",)),
        Case(L, "Maze.from_file(corrupt .png)", lambda t: (t / "a.png").write_bytes(b"\x89PNG")
             and Maze.from_file(t / "a.png"), ("a.png",)),
        Case(L, "Maze.from_file(.npy of strings)",
             lambda t: np.save(t / "a.npy", np.array([["a", "b"]])) or
             Maze.from_file(t / "a.npy"), ("a.npy",)),
        Case(L, "Maze.named('nope')", lambda t: Maze.named("nope"), ("nope", "classic")),
        Case(L, "generate('spiralz', 9, 9)",
             lambda t: __import__("maze").generate("spiralz", 9, 9, seed=0), ("spiralz",)),
        Case(L, "generate('braid', -3, 9)",
             lambda t: __import__("maze").generate("braid", -3, 9, seed=0), ("-3",)),
        # ---- metric board files (maze/layout.py from_yaml, maze/geometry.py)
        *[Case(L, f"board file with {what}", lambda t, text=text, f=f"{i}.yaml": (
            (t / f).write_text("size: [0.2, 0.1]\n" + text) and Maze.from_file(t / f)),
            (f"{i}.yaml", *named))
          for i, (what, text, named) in enumerate([
              ("a wall outside the area", "walls:\n  - [0.05, 0, 0.3, 0.01]\n",
               ("walls[0]", "outside")),
              ("x_max < x_min", "walls:\n  - [0, 0, 0.01, 0.01]\n  - [0.02, 0, 0.01, 0.01]\n",
               ("walls[1]", "x_max")),
              ("a NaN radius", "holes:\n  - [0, 0, .nan]\n", ("holes[0]",)),
              ("a negative radius", "holes:\n  - [0, 0, -0.007]\n", ("holes[0]", "radius")),
              ("a hole over a wall", "walls:\n  - [0, 0, 0.02, 0.01]\nholes:\n"
               "  - [0.025, 0.005, 0.007]\n", ("holes[0]", "overlaps")),
              ("a start too close to a wall", "start: [0.097, 0]\n", ("start", "no room")),
              ("a wall of text", "walls:\n  - [0, 0, a, 0.01]\n", ("walls[0]", "line 3")),
              ("an unknown field", "colour: red\n", ("colour",)),
          ])],
        # ---- boards (maze/board.py)
        Case(B, "Board(ball='lead')", lambda t: _board(ball="lead"), ("lead", "steel")),
        Case(B, "Board(actuator='hydraulic')", lambda t: _board(actuator="hydraulic"),
             ("hydraulic",)),
        Case(B, "Board(substeps=0)", lambda t: _board(substeps=0), ("substeps",)),
        Case(B, "Board(dt=nan)", lambda t: _board(dt=float("nan")), ("dt",)),
        Case(B, "Board(pid_gains=(1, 2))", lambda t: _board(pid_gains=(1, 2)), ("pid_gains",)),
        Case(B, "Board(max_speed=-1)", lambda t: _board(max_speed=-1.0), ("max_speed",)),
        Case(B, "Board(max_lift_speed=0)", lambda t: _board(max_lift_speed=0.0),
             ("max_lift_speed",)),
        # ---- env arguments (maze/env.py, maze/render.py)
        Case(E, "gym.make(render_mode='human') without a display",
             lambda t: _env(render_mode="human").close(), ("display",),
             timeout=15.0),
        Case(E, "gym.make(render_size=(-5, 10))", lambda t: _render(render_size=(-5, 10)),
             ("render_size",)),
        Case(E, "gym.make(goal_tolerance=nan)", lambda t: _step_env(goal_tolerance=float("nan")),
             ("goal_tolerance",)),
        Case(E, "gym.make(collision_penalty=nan)",
             lambda t: _step_env(collision_penalty=float("nan")), ("collision_penalty",)),
        Case(E, "gym.make(success_speed=-1)", lambda t: _step_env(success_speed=-1.0),
             ("success_speed",)),
        Case(E, "env.step after close()", lambda t: _closed_env_then("step"), ("closed",)),
        Case(E, "env.reset after close()", lambda t: _closed_env_then("reset"), ("closed",)),
        Case(E, "gym.make(max_tilt_deg=20)", lambda t: _env(max_tilt_deg=20.0),
             ("max_tilt_deg",)),
        Case(E, "gym.make(max_steps=0)", lambda t: _env(max_steps=0), ("max_steps",)),
        Case(E, "gym.make(maze='nope')", lambda t: _env(maze="nope"), ("nope",)),
        Case(E, "reset(options={'start': a wall})",
             lambda t: _env(maze="classic").reset(seed=0, options={
                 "start": Maze.named("classic").cell_to_world((0, 0))}), ("start", "wall")),
        Case(E, "reset(options={'start': off the board})",
             lambda t: _env(maze="classic").reset(seed=0, options={"start": (-0.15, -0.14)}),
             ("start", "outside")),
        Case(E, "LabyrinthLocal-v0(min_goal_dist > max_goal_dist)",
             lambda t: __import__("gymnasium").make("LabyrinthLocal-v0", maze="open",
                                                    min_goal_dist=0.1, max_goal_dist=0.05),
             ("min_goal_dist",)),
        # ---- planners (planners/)
        Case(P, "planners.build('convex', m, clearance='wide')",
             lambda t: _graph(clearance="wide"), ("clearance", "wide")),
        Case(P, "planners.build('convex', m, clearance=None) (the default)",
             lambda t: _graph(layout="classic", clearance=None), accept=_graph_ok),
        Case(P, "planners.build('convex', m, clearance=nan)",
             lambda t: _graph(clearance=float("nan")), ("clearance", "nan")),
        Case(P, "planners.build('convex', m, clearance=0.5)",
             lambda t: _graph(clearance=0.5), ("clearance",)),
        Case(P, "planners.build('convex', 'classic') (a layout name)",
             lambda t: _graph(layout="classic"), accept=_graph_ok),
        Case(P, "planners.build('convex', 42)", lambda t: _graph(layout=42), ("maze",)),
        Case(P, "planners.build('dfs', m)", lambda t: _graph("dfs"), ("dfs", "convex")),
        Case(P, "planners.build('convex', m, seed='abc')", lambda t: _graph(seed="abc"),
             ("seed", "abc")),
        Case(P, "planners.build('convex', m, px_per_cell=1000)",
             lambda t: _graph(px_per_cell=1000), ("px_per_cell",)),
        Case(P, "planners.build('convex', m, colour='red')",
             lambda t: _graph(colour="red"), ("colour",)),
        Case(P, "planners.build('prm', m, samples=-5)", lambda t: _graph("prm", samples=-5),
             ("samples", "-5")),
        Case(P, "planners.build('rrt', m, iterations='many')",
             lambda t: _graph("rrt", iterations="many"), ("iterations", "many")),
        Case(P, "planners.evaluate(g, m, n_pairs=-1)",
             lambda t: __import__("planners").evaluate(_graph(), "open", n_pairs=-1),
             ("n_pairs", "-1")),
        Case(P, "g.plan(start=(nan, 0))",
             lambda t: _graph().plan((float("nan"), 0.0), (0.0, 0.0)), ("start",)),
        Case(P, "g.plan(goal outside the board)",
             lambda t: _graph().plan((0.0, 0.0), (5.0, 5.0)), ("goal", "outside")),
        Case(P, "WaypointGraph.load(corrupt json)",
             lambda t: (t / "g.json").write_text("{nope") and
             __import__("planners").WaypointGraph.load(t / "g.json"), ("g.json",)),
        # ---- controllers (controllers/)
        Case(C, "make_controller('lqg')", lambda t: _controller("lqg"), ("lqg", "mpc")),
        Case(C, "make_controller('direction', gian=1)",
             lambda t: _controller("direction", gian=1.0), ("gian",)),
        Case(C, "make_controller('direction', gain=nan)",
             lambda t: _controller("direction", gain=float("nan")), ("gain", "nan")),
        Case(C, "make_controller('mpc', q_pos='x')",
             lambda t: _controller("mpc", q_pos="x"), ("q_pos", "'x'")),
        Case(C, "make_controller('ddpg', checkpoint=<missing>)",
             lambda t: _controller("ddpg", checkpoint=str(t / "none.pt")),
             ("export=checkpoints/ddpg_local_vel.pt", "controller.checkpoint=")),
        Case(C, "ddpg controller: an 8-entry policy on the 16-entry env",
             lambda t: _controller("ddpg", env=_env(), checkpoint=str(_policy(t, 8))),
             ("p.pt", "(8,)", "(16,)")),
        Case(C, "ddpg controller: action_repeat=0",
             lambda t: _controller("ddpg", checkpoint=str(_policy(t)), action_repeat=0),
             ("action_repeat",)),
        Case(C, "controller.act(obs, target_xy=(nan, 0))",
             lambda t: _controller("direction").act(
                 {"observation": np.zeros(16, np.float32)}, (float("nan"), 0.0)),
             ("target_xy",)),
        Case(C, "PlanFollower(low=None)", lambda t: _follower(low=None), ("low",)),
        Case(C, "PlanFollower(low=policy without physics, no ball_radius)",
             lambda t: _follower(low=_ActOnly(), dt=0.01), ("ball_radius",)),
        Case(C, "PlanFollower(radius=-1)",
             lambda t: _follower(low=_controller("direction"), radius=-1.0), ("radius",)),
        Case(C, "PlanFollower(planner='dfs')",
             lambda t: _follower(low=_controller("direction"), planner="dfs"), ("dfs",)),
        Case(C, "read_state(10 entries)",
             lambda t: __import__("controllers").read_state(np.zeros(10), 0.01), ("16",)),
        # ---- checkpoints (rl/)
        Case(K, "checkpoint with 200 flipped bytes", lambda t: _load(_damaged(t, "flip200")),
             ("p.pt",)),
        Case(K, "checkpoint cut in half", lambda t: _load(_damaged(t, "truncate")), ("p.pt",)),
        Case(K, "empty checkpoint file", lambda t: _load(_damaged(t, "empty")), ("p.pt",)),
        Case(K, "a text file as checkpoint", lambda t: _load(_damaged(t, "text")), ("p.pt",)),
        Case(K, "one weight changed, checksum kept", lambda t: _load(_damaged(t, "weight")),
             ("p.pt", "checksum")),
        Case(K, "checkpoint without config", lambda t: _load(_damaged(t, "noconfig")),
             ("p.pt", "config")),
        Case(K, "another file format", lambda t: _load(_damaged(t, "otherformat")),
             ("p.pt", "labyrinth-ddpg")),
        Case(K, "format version 99", lambda t: _load(_damaged(t, "version")),
             ("p.pt", "99")),
        Case(K, "a pickle that runs code", lambda t: _load(_damaged(t, "pickle")), ("p.pt",)),
        Case(K, "a folder as checkpoint", lambda t: _load(t), ("is a directory",)),
        Case(K, "a missing checkpoint", lambda t: _load(t / "gone.pt"),
             ("gone.pt", "does not exist")),
        Case(K, "load into an agent of another observation size",
             lambda t: __import__("rl").DDPG(12, 2, 2, hidden_sizes=(8, 8)).load(_policy(t)),
             ("obs_dim", "16", "12")),
        Case(K, "resume from best.pt (no replay buffer)",
             lambda t: _resume_from_best(t), ("replay buffer",)),
        # ---- CLI overrides (experiments/)
        Case(X, "experiments.run episodes=0", _cli("experiments.run", "episodes=0"),
             ("episodes", "0"), check=_no_metrics),
        Case(X, "experiments.run episodes=-1", _cli("experiments.run", "episodes=-1"),
             ("episodes", "-1"), check=_no_metrics),
        Case(X, "experiments.run seed=abc", _cli("experiments.run", "seed=abc"),
             ("seed", "abc"), check=_no_metrics),
        Case(X, "experiments.run maze=file (no maze.path)", _cli("experiments.run", "maze=file"),
             ("maze=file needs maze.path=<file>",), check=_no_metrics),
        Case(X, "experiments.run maze=file maze.path=/nope.txt",
             _cli("experiments.run", "maze=file", "maze.path=/nope.txt"), ("/nope.txt",),
             check=_no_metrics),
        Case(X, "experiments.run maze=nope", _cli("experiments.run", "maze=nope"),
             ("nope", "classic")),
        Case(X, "experiments.run controller=lqg", _cli("experiments.run", "controller=lqg"),
             ("lqg", "mpc")),
        Case(X, "experiments.run controller=direction controller.gain=abc",
             _cli("experiments.run", "controller=direction", "controller.gain=abc"),
             ("gain", "abc"), check=_no_metrics),
        Case(X, "experiments.run video=true video_size=-5",
             _cli("experiments.run", "video=true", "video_size=-5"), ("video_size", "-5"),
             check=_no_metrics),
        Case(X, "experiments.run video=true video_size=0",
             _cli("experiments.run", "video=true", "video_size=0"), ("video_size", "0"),
             check=_no_metrics),
        Case(X, "experiments.run goal_tolerance=nan", _cli("experiments.run", "goal_tolerance=nan"),
             ("goal_tolerance", "nan"), check=_no_metrics),
        Case(X, "experiments.run max_steps=0", _cli("experiments.run", "max_steps=0"),
             ("max_steps", "0"), check=_no_metrics),
        Case(X, "experiments.run controller=external (no _target_)",
             _cli("experiments.run", "controller=external"), ("controller._target_",),
             check=_no_metrics),
        Case(X, "experiments.run controller=external controller._target_=no.such.Policy",
             _cli("experiments.run", "controller=external", "controller._target_=no.such.Policy"),
             ("no.such.Policy",), check=_no_metrics),
        Case(X, "experiments.run controller=ddpg controller.checkpoint=/nope.pt",
             _cli("experiments.run", "controller=ddpg", "controller.checkpoint=/nope.pt"),
             ("/nope.pt", "export="), check=_no_metrics),
        Case(X, "experiments.run +planner=convex planner.clearance=-1",
             _cli("experiments.run", "+planner=convex", "planner.clearance=-1"),
             ("clearance", "-1"), check=_no_metrics),
        Case(X, "experiments.run -m hydra/launcher=ray (no plugin)",
             _cli("experiments.run", "hydra/launcher=ray", multirun=True),
             ("pip install hydra-ray-launcher",)),
        Case(X, "experiments.train seed=abc", _cli("experiments.train", "seed=abc"),
             ("seed", "abc")),
        Case(X, "experiments.train task.budget.n_epochs=0",
             _cli("experiments.train", "task.budget.n_epochs=0"), ("n_epochs", "0")),
        Case(X, "experiments.train resume=/nope/last.pt",
             _cli("experiments.train", "resume=/nope/last.pt"), ("resume", "/nope/last.pt")),
        Case(X, "experiments.train +rl.agent.learning_rate=0.1",
             _cli("experiments.train", "+rl.agent.learning_rate=0.1"), ("learning_rate",)),
        Case(X, "experiments.train task.budget.n_epoch=3 (a typo)",
             _cli("experiments.train", "task.budget.n_epoch=3"), ("n_epoch",)),
        Case(X, "experiments.plan (no planner)", _cli("experiments.plan"), ("+planner=",)),
        Case(X, "experiments.plan +planner=convex n_pairs=-1",
             _cli("experiments.plan", "+planner=convex", "n_pairs=-1"), ("n_pairs", "-1")),
    ]
    out += _more_cases()
    from experiments import faults

    out += faults.cases(Case, {c: c for c in CATEGORIES})
    return out


def _layout_file(name: str, content: bytes | str):
    """A layout file of ``content`` read with ``Maze.from_file``."""

    def run(tmp: Path):
        from maze import Maze

        path = tmp / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
        return Maze.from_file(path)

    return run


GRID = "#####\n#S.G#\n#####\n"


def _more_cases() -> list[Case]:
    """Strict files, plain numbers, checked options and the messages of the command lines."""
    import numpy as np

    from maze import Maze

    L, B, E, P, C, K, X, FI = CATEGORIES[:8]
    n = np.float64(-0.001)
    files = [
        ("typo.txt", "cellsize: 0.005\n" + GRID, ("typo.txt", "line 1", "'cellsize'",
                                                  "did you mean 'cell_size'")),
        ("twice.txt", "cell_size: 0.005\ncell_size: 0.01\n" + GRID,
         ("twice.txt", "line 2", "given twice", "line 1")),
        ("metres.txt", "cell_size: 20\n" + GRID, ("metres.txt", "line 1", "cell_size 20",
                                                  "0.1 mm and 10 cm")),
        ("huge.txt", "cell_size: 1e150\n" + GRID, ("huge.txt", "cell_size 1e+150 m")),
        ("tiny.txt", "cell_size: 0.00001\n" + GRID, ("tiny.txt", "cell_size 1e-05 m")),
        ("inf.txt", "cell_size: inf\n" + GRID, ("inf.txt", "line 1", "cell_size")),
        ("margin.txt", "margin: -0.001\n" + GRID, ("margin.txt", "line 1", "margin")),
        ("meta.txt", "meta: [1, 2]\n" + GRID, ("meta.txt", "line 1", "JSON object")),
        ("binary.txt", b"\xff\xfe\x00#S.G", ("binary.txt", "not a text file")),
        ("twice.yaml", "size: [0.2, 0.1]\nsize: [0.3, 0.1]\n",
         ("twice.yaml", "line 2", "'size' given twice", "line 1")),
        ("holes.yaml", "size: [0.2, 0.1]\nholes: []\nholes: [[0, 0, 0.007]]\n",
         ("holes.yaml", "line 3", "'holes' given twice")),
        ("margn.yaml", "size: [0.2, 0.1]\nhole_margn: 0.001\n",
         ("margn.yaml", "line 2", "did you mean 'hole_margin'")),
        ("mm.yaml", "size: [276, 231]\nholes:\n  - [0, 0, 7.5]\n",
         ("mm.yaml", "line 1", "276 x 231 m", "add 'units: mm'")),
        ("m-as-mm.yaml", "units: mm\nsize: [0.276, 0.231]\n",
         ("m-as-mm.yaml", "line 2", "0.276 x 0.231 mm", "remove 'units: mm'")),
        ("small.yaml", "size: [0.01, 0.3]\n", ("small.yaml", "0.01 x 0.3 m", "2 cm and 5 m")),
        ("big.yaml", "size: [9, 9]\n", ("big.yaml", "9 x 9 m", "2 cm and 5 m")),
        ("units.yaml", "units: cm\nsize: [27, 23]\n", ("units.yaml", "line 1", "units")),
        ("list.yaml", "- 0.2\n- 0.1\n", ("list.yaml", "mapping")),
        ("empty.yaml", "", ("empty.yaml", "mapping")),
        ("empty.npy", b"", ("empty.npy", "empty or cut-short")),
        ("empty.png", b"", ("empty.png", "unreadable image")),
        ("cut.npy", b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order'",
         ("cut.npy",)),
    ]
    out = [Case(FI, f"layout file {name}", _layout_file(name, content), named)
           for name, content, named in files]
    out += [
        Case(FI, "board file with 7e-3 (a YAML 1.1 string) read as a number",
             _layout_file("exp.yaml", "size: [0.276, 0.231]\nholes:\n  - [0, 0, 7e-3]\n"
                                      "margin: 1e-4\n"),
             accept=lambda m: abs(float(m.geometry.holes[0, 2]) - 0.007) < 1e-12
             and abs(m.margin - 1e-4) < 1e-12),
        Case(FI, "a folder named board.yaml", lambda t: (t / "board.yaml").mkdir() or
             Maze.from_file(t / "board.yaml"), ("board.yaml",)),
        Case(FI, "a text layout keeps its notes through to_ascii",
             lambda t: Maze.from_ascii(Maze(np.pad(np.zeros((3, 3), bool), 1, constant_values=1),
                                            cell_size=0.005, meta={"seed": 3, "margin": 0.0004}
                                            ).to_ascii()),
             accept=lambda m: m.meta == {"seed": 3, "margin": 0.0004} and m.cell_size == 0.005),
        Case(FI, "WaypointGraph.load of a graph built on another cell size (a saved file)",
             lambda t: _saved_graph_elsewhere(t), ("built on",)),
        # ---- numbers printed plainly, numpy scalars accepted
        Case(L, "Maze.from_array(cell_size=20) (metres by mistake)",
             lambda t: Maze.from_array(np.zeros((3, 3)), cell_size=20),
             ("cell_size 20", "cell sizes are in metres")),
        Case(L, "Maze.from_geometry(size in millimetres)",
             lambda t: Maze.from_geometry((276.0, 231.0)), ("276 x 231 m", "2 cm and 5 m")),
        Case(L, "Maze.from_geometry(size=(0.2, np.float64(-0.001)))",
             lambda t: Maze.from_geometry((0.2, n)), ("size", "-0.001")),
        Case(L, "map_from_image(resolution=0.003) (coarser than the walls)",
             lambda t: _seen_map(resolution=0.003), ("resolution=0.003", "walls")),
        Case(E, "LabyrinthLocal-v0(min_goal_dist=0.5) on a 28 cm board",
             lambda t: __import__("gymnasium").make("LabyrinthLocal-v0", maze="wooden",
                                                    min_goal_dist=0.5, max_goal_dist=0.6),
             ("min_goal_dist=0.5", "0.276 x 0.231 m")),
        Case(E, "gym.make(render_size=(np.float64(64), np.float64(48)))",
             lambda t: _render(render_size=(np.float64(64), np.float64(48))),
             accept=lambda r: r == ("rendered", (48, 64, 3))),
        Case(E, "gym.make(goal_tolerance=np.float64(-0.001))",
             lambda t: _env(goal_tolerance=n), ("goal_tolerance", "-0.001")),
        Case(E, "gym.make(max_steps=np.int64(0))", lambda t: _env(max_steps=np.int64(0)),
             ("max_steps", "0")),
        Case(E, "gym.make(render_size=(np.float64(0), 64))",
             lambda t: _render(render_size=(np.float64(0), 64)), ("render_size", "0")),
        Case(P, "speed_profile(corner_room=nan)",
             lambda t: __import__("planners").speed_profile(
                 np.array([[0, 0], [0.05, 0], [0.05, 0.05]]), 0.5, 0.3,
                 corner_room=float("nan")), ("corner_room", "nan")),
        Case(P, "speed_profile(corner_room=-0.01)",
             lambda t: __import__("planners").speed_profile(
                 np.array([[0, 0], [0.05, 0], [0.05, 0.05]]), 0.5, 0.3, corner_room=-0.01),
             ("corner_room", "-0.01")),
        Case(P, "planners.check_course(m) (a maze, not a C-space)",
             lambda t: __import__("planners").check_course(Maze.named("wooden")),
             accept=lambda v: isinstance(v, list)),
        Case(P, "planners.check_course(42)",
             lambda t: __import__("planners").check_course(42), ("CSpace", "int")),
        Case(P, "planners.build('convex', m, clearance=np.float64(-0.001))",
             lambda t: _graph(clearance=n), ("clearance=-0.001",)),
        Case(C, "PlanFollower given a graph built on another maze",
             lambda t: _follower(low=_controller("direction"),
                                 planner=_graph(layout="classic")),
             ("'classic'", "'open'", "walls")),
        Case(C, "PlanFollower(horizon=0)",
             lambda t: _follower(low=_controller("direction"), horizon=0), ("horizon", "0")),
        Case(C, "PlanFollower(lost_steps=-3)",
             lambda t: _follower(low=_controller("direction"), lost_steps=-3),
             ("lost_steps", "-3")),
        Case(C, "PlanFollower(early_speed=nan)",
             lambda t: _follower(low=_controller("direction"), early_speed=float("nan")),
             ("early_speed", "nan")),
        Case(C, "PlanFollower(max_speed=np.float64(-0.001))",
             lambda t: _follower(low=_controller("direction"), max_speed=n),
             ("max_speed", "-0.001")),
        Case(K, "resume with the replay file cut short", lambda t: _resume_damaged(t, "cut"),
             ("replay-000001.npz", "checksum")),
        Case(K, "resume from a last.pt whose generation was replaced",
             lambda t: _resume_damaged(t, "stale"),
             ("replay-000001.npz", "generation 1", "is gone", "replay-000002.npz")),
        Case(K, "resume with the replay file of another generation in its place",
             lambda t: _resume_damaged(t, "swap"), ("replay-000001.npz",)),
        # ---- command lines
        Case(X, "experiments.train seed=-1", _cli("experiments.train", "seed=-1"),
             ("seed", ">= 0", "-1")),
        Case(X, "experiments.train export=<a folder inside a file>",
             lambda t: (t / "f").write_text("x") and _cli("experiments.train",
                                                          f"export={t / 'f' / 'p.pt'}")(t),
             ("export=", "cannot write into"), check=_no_training),
        Case(X, "experiments.train final_eval_episodes=0 export=<file> (was skipped silently)",
             lambda t: _train_exports(t), accept=lambda v: v is True),
        Case(X, "experiments.train task=local_vel task.n_envs=200 (more memory than there is)",
             _cli("experiments.train", "task=local_vel", "task.n_envs=200"),
             ("task.n_envs=200", "GB", "lower task.n_envs"), check=_no_training),
        Case(X, "experiments.run controller=external controller._target_=nosuch.Policy",
             _cli("experiments.run", "controller=external", "controller._target_=nosuch.Policy"),
             ("nosuch.Policy", "No module named 'nosuch'"), check=_no_metrics),
        Case(X, "experiments.run maze=file (the hint names board files)",
             _cli("experiments.run", "maze=file"), (".yaml",), check=_no_metrics),
        Case(X, "experiments.run episodes=0 prints one line, not a traceback",
             lambda t: _one_line(t, "episodes=0"), accept=lambda v: v is True),
        Case(X, "experiments.run maze=file maze.path=<board in mm without units>",
             lambda t: (t / "mm.yaml").write_text("size: [276, 231]\n") and _cli(
                 "experiments.run", "maze=file", f"maze.path={t / 'mm.yaml'}")(t),
             ("mm.yaml", "add 'units: mm'"), check=_no_metrics),
    ]
    return out


def _seen_map(**kwargs):
    import vision

    env = _env(maze="wooden", render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
    finally:
        env.close()
    return vision.map_from_image(frame, size=(0.276, 0.231), **kwargs)


def _saved_graph_elsewhere(tmp: Path):
    """A graph saved on one maze and given to a follower on another."""
    import planners

    g = _graph(layout="classic")
    g.save(tmp / "g.json")
    loaded = planners.WaypointGraph.load(tmp / "g.json")
    return _follower(low=_controller("direction"), planner=loaded)


def _point_mass_training(epochs: int, **kwargs):
    """A tiny point-mass training of ``epochs`` epochs (``train`` keyword arguments)."""
    from rl import TrainConfig, make_agent_and_buffer, train
    from rl.pointmass import PointMassGoalEnv

    env = PointMassGoalEnv(max_episode_steps=10)
    agent, buffer = make_agent_and_buffer(env, 0, capacity=8,
                                          agent_kwargs={"hidden_sizes": (8, 8)})
    config = TrainConfig(n_epochs=epochs, n_cycles=1, n_episodes_per_cycle=1, n_batches=1,
                         batch_size=4, n_eval_episodes=1, progress=False)
    return train(env, agent, buffer, config, **kwargs)


def _resume_damaged(tmp: Path, how: str):
    _point_mass_training(1, checkpoint_dir=tmp)
    replay = tmp / "replay-000001.npz"
    if how == "cut":
        replay.write_bytes(replay.read_bytes()[:200])
    elif how in ("stale", "swap"):
        (tmp / "last.pt").rename(tmp / "stale.pt")
        _point_mass_training(2, checkpoint_dir=tmp, resume=tmp / "stale.pt")
        if how == "swap":
            (tmp / "replay-000002.npz").rename(replay)
        return _point_mass_training(3, resume=tmp / "stale.pt")
    return _point_mass_training(2, resume=tmp / "last.pt")


def _no_training(tmp: Path) -> str | None:
    out = tmp / "out"
    for name in ("tb", "result.json", "checkpoints"):
        if (out / name).exists():
            return f"trained before refusing ({name} exists)"
    return None


def _train_exports(tmp: Path) -> bool:
    from experiments.faults import TRAIN, entry

    export = tmp / "policy.pt"
    code = entry("experiments.train", *TRAIN, "final_eval_episodes=0", f"export={export}",
                 f"hydra.run.dir={tmp / 'out'}")
    result = json.loads((tmp / "out" / "result.json").read_text())
    return code == 0 and export.is_file() and result.get("exported_to") == str(export)


def _one_line(tmp: Path, override: str) -> bool:
    """A config error prints its message in one line (no traceback)."""
    import contextlib
    import io

    from experiments.faults import entry

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = entry("experiments.run", override, f"hydra.run.dir={tmp / 'out'}")
    text = err.getvalue()
    return code == 1 and "Traceback" not in text and "episodes: must be an integer" in text


def _resume_from_best(tmp: Path):
    result = _point_mass_training(1, checkpoint_dir=tmp)
    return _point_mass_training(2, resume=result.best_checkpoint)


# ------------------------------------------------------------------------------ running
def _child(case: Case, tmp: Path, report: Path) -> None:
    """Runs ``case`` in the forked child; writes what happened to ``report``."""
    log = os.open(tmp / "output.txt", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(log, 1)
    os.dup2(log, 2)
    result: dict[str, Any] = {"raised": False}
    try:
        value = case.run(tmp)
        result["returned"] = repr(value)[:300]
        if case.accept is not None:
            result["accepted"] = bool(case.accept(value))
    except SystemExit as exc:  # a command line that Hydra ended
        result.update(raised=True, type="SystemExit", code=exc.code, message=str(exc.code))
    except BaseException as exc:  # noqa: BLE001 (every exception is an outcome here)
        result.update(raised=True, type=type(exc).__name__, message=str(exc),
                      trace=traceback.format_exc()[-2000:])
    if case.check is not None:
        result["check"] = case.check(tmp)
    sys.stdout.flush()
    sys.stderr.flush()
    report.write_text(json.dumps(result, default=str))


def run_case(case: Case, timeout: float | None = None) -> Outcome:
    """Runs ``case`` in a forked process and judges what it did."""
    timeout = case.timeout if timeout is None else timeout
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="robustness-") as folder:
        tmp = Path(folder)
        report = tmp / "result.json"
        ctx = multiprocessing.get_context("fork")
        proc = ctx.Process(target=_child, args=(case, tmp, report), daemon=True)
        proc.start()
        proc.join(timeout)
        if proc.is_alive():
            os.kill(proc.pid, signal.SIGKILL)
            proc.join()
            return Outcome(case, "kill", f"hung for more than {timeout:.0f} s",
                           time.perf_counter() - t0)
        output = (tmp / "output.txt").read_text(errors="replace") \
            if (tmp / "output.txt").is_file() else ""
        seconds = time.perf_counter() - t0
        if not report.is_file():
            code = proc.exitcode
            how = f"signal {signal.Signals(-code).name}" if code is not None and code < 0 \
                else f"exit status {code}"
            last = output.strip().splitlines()[-1] if output.strip() else "no output"
            return Outcome(case, "kill", f"process ended by {how} without a Python exception "
                                         f"({last[:160]})", seconds)
        result = json.loads(report.read_text())
    return _judge(case, result, output, seconds)


def _judge(case: Case, result: dict, output: str, seconds: float) -> Outcome:
    problem = result.get("check")
    if case.accept is not None:
        if result["raised"]:
            return Outcome(case, "unnamed", f"refused: {result['type']}: "
                                            f"{_first(result['message'])}", seconds)
        if not result.get("accepted"):
            return Outcome(case, "silent", f"accepted with a wrong result: {result['returned']}",
                           seconds)
        return Outcome(case, "accepted", "accepted, right result", seconds)
    if not result["raised"] or (result["type"] == "SystemExit" and result.get("code") in (0,
                                                                                         None)):
        return Outcome(case, "silent", f"no error: returned {result.get('returned')}", seconds)
    if result["type"] == "SystemExit":  # the message went to the command line's output
        text = output + "\n" + str(result.get("message") or "")
    else:
        text = f"{result['type']}: {result['message']}"
    missing = [s for s in case.names if s.lower() not in text.lower()]
    if "np.float" in text or "np.int" in text:
        return Outcome(case, "unnamed", f"numbers printed as numpy reprs: "
                                        f"{_first(_error_line(text, case.names))}", seconds)
    if problem:
        return Outcome(case, "silent", f"error, but {problem}", seconds)
    if missing:
        return Outcome(case, "unnamed", f"the error does not name {missing}: "
                                        f"{_first(_error_line(text))}", seconds)
    return Outcome(case, "named", _first(_error_line(text, case.names)), seconds)


def _error_line(text: str, names: tuple[str, ...] = ()) -> str:
    """The line of a command line's output that carries the error (the one naming the problem,
    where one does)."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    for ln in reversed(lines):
        if names and names[0].lower() in ln.lower():
            return ln
    for ln in reversed(lines):
        if ln.startswith("Set the environment variable HYDRA_FULL_ERROR"):
            continue
        if "Error" in ln or "error" in ln or "Exception" in ln:
            return ln
    return lines[-1] if lines else ""


def _first(text: str, n: int = 150) -> str:
    line = str(text).strip().splitlines()[0] if str(text).strip() else ""
    return line if len(line) <= n else line[: n - 3] + "..."


def summarize(outcomes: list[Outcome]) -> list[dict]:
    """Rows per category and overall: cases, kills, silent, named (share of due errors)."""
    rows = []
    for cat in (*CATEGORIES, "overall"):
        sel = [o for o in outcomes if cat == "overall" or o.case.category == cat]
        if not sel:
            continue
        due = [o for o in sel if o.case.accept is None and o.kind != "kill"]
        named = sum(o.kind == "named" for o in due)
        rows.append({
            "category": cat, "cases": len(sel), "kills": sum(o.kind == "kill" for o in sel),
            "silent": sum(o.kind == "silent" for o in sel),
            "named_pct": 100.0 * named / len(due) if due else math.nan,
            "accepted": sum(o.kind == "accepted" for o in sel),
            "failing": sum(not o.ok for o in sel),
        })
    return rows


MEANING = {
    "layouts": "grid layouts and metric boards given as arrays, text, images, generators and "
               "`Maze.from_geometry`: shapes, values, sizes in the wrong unit",
    "boards": "the PyBullet board's arguments (ball, actuator, substeps, gains, limits)",
    "env arguments": "`gym.make` arguments, resets with bad starts and goals, a closed env; "
                     "numpy scalars accepted, numbers printed plainly",
    "planners": "`planners.build` / `evaluate` / `plan`, speed profiles, course checks",
    "controllers": "`make_controller` options, external policies, the `PlanFollower`'s "
                   "options and a graph of another maze",
    "checkpoints": "damaged, foreign and mismatched policy files; resumes from a wrong or "
                   "stale checkpoint generation or a damaged replay file",
    "CLI overrides": "command lines of `experiments.run`, `train` and `plan` with bad "
                     "values: one line naming the key, no result left, nothing trained first",
    "files": "layout and board files with typos, repeated keys, wrong units, empty or cut "
             "files (named with file and line)",
    "caches": "damaged dynamics cache files (named in a warning, moved aside, rebuilt) and a "
              "cache that cannot be written",
    "faults": "real runs and trainings killed with SIGKILL at every write point (begin, torn, "
              "written, replaced of each file) and a full disk (ENOSPC) at each write: a "
              "training resumes bitwise like an uninterrupted run, a run leaves its complete "
              "result or nothing a report counts, a full disk fails naming the file",
    "concurrency": "runs, trainings and sweeps started in the same second, processes healing "
                   "one cache at once: separate, complete, identical results",
}


# The cases' temporary folders, shown as <tmp> (the page stays the same from run to run).
_TEMP = re.compile(re.escape(tempfile.gettempdir().rstrip("/")) + r"/robustness-[^/\s'\"):]+")


def markdown(outcomes: list[Outcome]) -> str:
    """The docs page: what each category tries, the table per category and every case."""
    rows = summarize(outcomes)
    out = ["# Robustness", "",
           "Generated by `python -m experiments.bench robustness --markdown docs/robustness.md` "
           "(every case runs in a process of its own, so a case that kills the process is "
           "counted, not fatal).", "",
           "A case either must fail with an exception whose message names the problem (the "
           "key, the value, the file and line), or, where the input is fine or the situation "
           "is a fault the code must survive, must give the right result. *kills*: the process "
           "ended without a Python exception (a signal, an abort, a hang); *silent*: no error "
           "where one was due, or a wrong result; *named*: share of the due errors that name "
           "their problem (a number printed as `np.float64(...)` does not count).", "",
           "| category | what is tried | cases | kills | silent | named | accepted | failing |",
           "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        pct = "-" if math.isnan(r["named_pct"]) else f"{r['named_pct']:.0f} %"
        what = MEANING.get(r["category"], "all of the above")
        out.append(f"| {r['category']} | {what} | {r['cases']} | {r['kills']} | {r['silent']} | "
                   f"{pct} | {r['accepted']} | {r['failing']} |")
    out += ["", "## Every case", ""]
    for cat in CATEGORIES:
        sel = [o for o in outcomes if o.case.category == cat]
        if not sel:
            continue
        out += [f"### {cat}", "", "| case | outcome | message or result |", "|---|---|---|"]
        for o in sel:
            detail = _TEMP.sub("<tmp>", o.detail).replace("|", "\\|").replace("`", "'")
            out.append(f"| {o.case.name.replace('|', '/')} | {o.kind} | {detail} |")
        out.append("")
    return "\n".join(out)


def _print(outcomes: list[Outcome], verbose: bool) -> None:
    for o in outcomes:
        if verbose or not o.ok:
            mark = "ok  " if o.ok else o.kind.upper()
            print(f"{mark:8s} {o.case.category:13s} {o.case.name}: {o.detail}")
    print()
    head = (f"{'category':14s} {'cases':>5s} {'kills':>5s} {'silent':>6s} {'named':>7s} "
            f"{'accepted':>8s} {'failing':>8s}")
    print(head)
    print("-" * len(head))
    for r in summarize(outcomes):
        pct = "-" if math.isnan(r["named_pct"]) else f"{r['named_pct']:.0f} %"
        print(f"{r['category']:14s} {r['cases']:5d} {r['kills']:5d} {r['silent']:6d} "
              f"{pct:>7s} {r['accepted']:8d} {r['failing']:8d}")


def _warm_up(table: list[Case]) -> None:
    """Pays the first-use costs (torch's lazy set-up, a first env and graph) once, in the parent,
    so that no forked case pays them again; measures the references of the fault and
    concurrency cases when the table holds some."""
    import torch

    torch.set_num_threads(1)  # (forked cases must not inherit a busy thread pool)
    with tempfile.TemporaryDirectory() as folder:
        _load(_policy(Path(folder)))
        _env().close()
        _graph()
    if any(c.category in NEEDS_REFERENCES for c in table):
        from experiments import faults

        faults.references()


def run_all(table: list[Case], jobs: int = 1) -> list[Outcome]:
    """Runs the cases, ``jobs`` at a time (each in its own forked process), in table order."""
    if jobs <= 1:
        return [run_case(c) for c in table]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(jobs) as pool:  # threads only wait for their forked case
        return list(pool.map(run_case, table))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bench robustness",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", default=None, help="also write the outcomes to this file")
    parser.add_argument("-k", default=None, help="only cases whose name contains this text")
    parser.add_argument("-v", "--verbose", action="store_true", help="print every case")
    parser.add_argument("-j", "--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="cases run at once (default: 2, or 1 on one core)")
    parser.add_argument("--markdown", default=None, metavar="FILE",
                        help="also write the table as markdown (docs/robustness.md)")
    args = parser.parse_args(argv)
    # The cases' own imports, once, before forking.
    import controllers  # noqa: F401
    import experiments.faults  # noqa: F401
    import experiments.results  # noqa: F401
    import experiments.runner  # noqa: F401
    import experiments.training  # noqa: F401
    import maze  # noqa: F401
    import planners  # noqa: F401
    import rl  # noqa: F401

    table = [c for c in cases() if args.k is None or args.k.lower() in c.name.lower()]
    _warm_up(table)
    t0, c0 = time.perf_counter(), os.times()
    outcomes = run_all(table, args.jobs)
    _print(outcomes, args.verbose)
    overall = summarize(outcomes)[-1]
    c1 = os.times()
    cpu = c1.children_user + c1.children_system - c0.children_user - c0.children_system
    print(f"\n{len(outcomes)} cases in {cpu:.0f} s of CPU ({time.perf_counter() - t0:.0f} s "
          f"wall, {args.jobs} at a time, load {os.getloadavg()[0]:.1f}); failing: "
          f"{overall['failing']}")
    targets = [("cases >= 170", overall["cases"] >= 170), ("kills 0", overall["kills"] == 0),
               ("silent 0", overall["silent"] == 0),
               ("named 100 %", overall["named_pct"] == 100.0)]
    print("  ".join(f"{'PASS' if ok else 'MISS'} {name}" for name, ok in targets))
    from experiments.io import write_text

    if args.markdown:
        write_text(args.markdown, markdown(outcomes))
        print(f"table: {args.markdown}")
    if args.json:
        write_text(args.json, json.dumps([
            {"category": o.case.category, "name": o.case.name,
             "kind": o.kind, "ok": o.ok, "detail": o.detail, "seconds": round(o.seconds, 2)}
            for o in outcomes], indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
