"""The fault, concurrency and cache cases of ``python -m experiments.bench robustness``.

- *faults*: a real ``experiments.run`` and ``experiments.train`` (tiny budgets) killed with
  SIGKILL at each write point of :mod:`maze.files` (every file they write, at ``begin``,
  ``torn``, ``written`` and ``replaced``), and the same with a full disk (ENOSPC) at each write.
  A killed training must resume (``resume=<run>/checkpoints/last.pt``, or start again when no
  checkpoint was complete) to bitwise the same result as an uninterrupted run; a killed run
  must leave either its complete ``metrics.json`` (bitwise the reference's) or nothing a report
  counts. A full disk must fail naming the file, with no result left.
- *concurrency*: four runs, four trainings and two sweeps started in the same second, and four
  processes healing one damaged cache at once: separate, complete results.
- *caches*: damaged dynamics cache files are named, moved aside and rebuilt.

The uninterrupted references (and the numbering of the write points) are measured once, in
the benchmark's process, before the cases are forked (:func:`references`).
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

OK = "as an uninterrupted run"
RUN = ("controller=direction", "maze=open", "episodes=1", "max_steps=30", "progress=false")
TRAIN = ("task=local", "task.layouts=[open]", "task.generated=[]", "task.max_episode_steps=20",
         "task.chain_hops=1", "task.budget.n_epochs=2", "task.budget.n_cycles=1",
         "task.budget.n_episodes_per_cycle=1", "task.budget.n_batches=1",
         "task.budget.n_eval_episodes=1", "final_eval_episodes=1", "rl.agent.hidden_sizes=[8,8]",
         "rl.replay.capacity=4", "rl.schedule.batch_size=4", "progress=false")
PHASES = ("begin", "torn", "written", "replaced")
# The files a tiny training writes, in order: (name, occurrence).
TRAIN_FILES = (("replay-000001.npz", 1), ("last.pt", 1), ("best.pt", 1),
               ("replay-000002.npz", 1), ("last.pt", 2), ("policy.json", 1), ("policy.pt", 1),
               ("result.json", 1))
RUN_FILES = (("trajectory.png", 1), ("timings.json", 1), ("metrics.json", 1))
CACHE_PLAN = {"n_commands": 6, "hold_steps": 12, "settle_steps": 2}

_REF: dict[str, Any] = {}


# ---------------------------------------------------------------------------- running entries
def entry(module: str, *overrides: str, cwd: Path | None = None) -> int:
    """Runs an entry point's command line in this process (as ``python -m``); its exit code."""
    import importlib

    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    mod = importlib.import_module(module)
    sys.argv = [str(mod.__file__), *overrides]
    os.environ["HYDRA_MAIN_MODULE"] = "__main__"
    old = Path.cwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        mod.main()
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 1
    finally:
        os.chdir(old)
    return 0


def in_child(fn: Callable[[], Any]) -> int:
    """Runs ``fn`` in a forked process; its wait status (``os.waitpid``)."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        code = 0
        try:
            fn()
        except BaseException:  # noqa: BLE001 (the child reports by its exit status only)
            code = 3
        os._exit(code)
    return os.waitpid(pid, 0)[1]


def at_once(n: int, fn: Callable[[], int | None]) -> list[int]:
    """Runs ``fn`` in ``n`` processes forked at once; their wait statuses (0: ``fn`` returned 0
    or None)."""
    pids = []
    for _ in range(n):
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child
            code = 3
            try:
                code = int(fn() or 0)
            finally:
                os._exit(code)
        pids.append(pid)
    return [os.waitpid(p, 0)[1] for p in pids]


def _killed(status: int) -> bool:
    return os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL


def _points(record: Path) -> dict[tuple[str, int, str], int]:
    """``(file, occurrence, phase) -> write point`` of a recorded run."""
    out: dict[tuple[str, int, str], int] = {}
    seen: dict[str, int] = {}
    for line in record.read_text().splitlines():
        n, name, phase = line.split()[:3]
        if phase == "begin":
            seen[name] = seen.get(name, 0) + 1
        out[(name, seen.get(name, 1), phase)] = int(n)
    return out


# ---------------------------------------------------------------------------- references
def _digest(path: Path) -> str | None:
    from rl import DDPG, content_digest

    return content_digest(DDPG.read_checkpoint(path)["agent"]) if path.is_file() else None


def train_outcome(run_dir: Path, export: Path, last: Path | None = None) -> dict:
    """What a training left: its results, and the agent states of best.pt, last.pt and the
    export (content digests)."""
    r = json.loads((run_dir / "result.json").read_text())
    keys = ("success_per_epoch", "total_agent_steps", "total_episodes", "best_success",
            "final_evaluation")
    return {**{k: r[k] for k in keys}, "best": _digest(run_dir / "checkpoints" / "best.pt"),
            "last": _digest(last or run_dir / "checkpoints" / "last.pt"),
            "export": _digest(export)}


def references() -> dict[str, Any]:
    """The uninterrupted tiny run and training, with their write points (once per process)."""
    if _REF:
        return _REF
    import contextlib
    import io

    from maze.files import inject

    root = Path(tempfile.mkdtemp(prefix="robustness-ref-"))
    atexit.register(shutil.rmtree, root, True)
    export = root / "export" / "policy.pt"
    quiet = io.StringIO()  # (the entry points' own output is not the benchmark's)
    with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
        with inject(f"record={root / 'run.points'}"):
            code = entry("experiments.run", *RUN, f"hydra.run.dir={root / 'run'}")
        with inject(f"record={root / 'train.points'}"):
            code += entry("experiments.train", *TRAIN, f"export={export}",
                          f"hydra.run.dir={root / 'train'}")
    if code:
        raise RuntimeError(f"the reference run or training failed:\n{quiet.getvalue()[-3000:]}")
    _REF.update(root=root, run_metrics=(root / "run" / "metrics.json").read_bytes(),
                run_points=_points(root / "run.points"),
                train=train_outcome(root / "train", export),
                train_points=_points(root / "train.points"))
    return _REF


def _point(kind: str, name: str, occurrence: int, phase: str) -> int:
    points = references()[f"{kind}_points"]
    if (name, occurrence, phase) not in points:
        raise RuntimeError(f"the reference {kind} has no write point {phase} of {name} "
                           f"#{occurrence}")
    return points[(name, occurrence, phase)]


# ---------------------------------------------------------------------------- faults
def kill_training(name: str, occurrence: int, phase: str) -> Callable[[Path], Any]:
    """A training SIGKILLed at one write point, then resumed (or started again)."""

    def run(tmp: Path):
        from maze.files import inject

        n = _point("train", name, occurrence, phase)
        killed, export = tmp / "killed", tmp / "killed-export" / "policy.pt"

        def go():
            with inject(f"kill@{n}"):
                entry("experiments.train", *TRAIN, f"export={export}",
                      f"hydra.run.dir={killed}")

        status = in_child(go)
        if not _killed(status):
            raise RuntimeError(f"the training was not killed at write point {n} (status "
                               f"{status})")
        if (killed / "result.json").is_file():  # killed after its last write: complete
            return _compare(train_outcome(killed, export))
        last = killed / "checkpoints" / "last.pt"
        again, export2 = tmp / "resumed", tmp / "resumed-export" / "policy.pt"
        extra = [f"resume={last}"] if last.is_file() else []
        code = entry("experiments.train", *TRAIN, *extra, f"export={export2}",
                     f"hydra.run.dir={again}")
        if code:
            raise RuntimeError(f"the resumed training failed (exit {code}); see its output")
        final_last = again / "checkpoints" / "last.pt"
        return _compare(train_outcome(again, export2,
                                      final_last if final_last.is_file() else last))

    return run


def _compare(got: dict) -> str | dict:
    want = references()["train"]
    diff = {k: (got[k], want[k]) for k in want if got[k] != want[k]}
    return OK if not diff else {"differs": sorted(diff)}


def kill_run(name: str, phase: str) -> Callable[[Path], Any]:
    """A run SIGKILLed at one write point: its folder holds the complete metrics.json (bitwise
    the reference's) or nothing a report counts."""

    def run(tmp: Path):
        from experiments.results import collect
        from maze.files import inject

        n = _point("run", name, 1, phase)
        out = tmp / "run"

        def go():
            with inject(f"kill@{n}"):
                entry("experiments.run", *RUN, f"hydra.run.dir={out}")

        if not _killed(in_child(go)):
            raise RuntimeError(f"the run was not killed at write point {n}")
        runs, episodes = collect([tmp])
        metrics = out / "metrics.json"
        if metrics.is_file():
            ok = (metrics.read_bytes() == references()["run_metrics"]
                  and list(runs["status"]) == ["ok"] and len(episodes) == 1)
            return OK if ok else {"metrics.json": "differs from the reference's or not counted"}
        if list(runs["status"]) != ["incomplete"] or len(episodes):
            return {"report": list(runs["status"])}
        return OK

    return run


def full_disk_run(point: tuple[str, str] | None) -> Callable[[Path], Any]:
    """A run whose disk is full at one write (``None``: from the first write on)."""

    def run(tmp: Path):
        from maze.files import inject

        spec = f"enospc@{_point('run', point[0], 1, point[1])}" if point else "enospc@1+"
        out = tmp / "out"
        with inject(spec):
            code = entry("experiments.run", *RUN, f"hydra.run.dir={out}")
        raise SystemExit(code)  # as the command line ends (its message went to the output)

    return run


def full_disk_training(name: str, occurrence: int) -> Callable[[Path], Any]:
    def run(tmp: Path):
        from maze.files import inject

        n = _point("train", name, occurrence, "torn")
        out = tmp / "out"
        with inject(f"enospc@{n}"):
            code = entry("experiments.train", *TRAIN, f"export={tmp / 'export' / 'policy.pt'}",
                         f"hydra.run.dir={out}")
        raise SystemExit(code)

    return run


def no_result(expect_error: bool = True) -> Callable[[Path], str | None]:
    """A check: no result a report would count, and ``error.txt`` saying why."""

    def check(tmp: Path) -> str | None:
        out = tmp / "out"
        for name in ("metrics.json", "result.json", "trajectory.png"):
            if (out / name).exists():
                return f"left {name} behind"
        if list(out.glob(".*.tmp*")):
            return "left a temporary file behind"
        if expect_error and not (out / "error.txt").is_file():
            return "left no error.txt"
        last = out / "checkpoints" / "last.pt"
        if last.is_file():
            from rl import DDPG

            extra = DDPG.read_checkpoint(last)["extra"]
            if not (last.parent / extra["replay_file"]).is_file():
                return f"last.pt names a missing {extra['replay_file']}"
        return None

    return check


def kill_cache_write(phase: str) -> Callable[[Path], Any]:
    """The dynamics cache's writer killed at one write point; the next reader gets the same
    samples (rebuilt or read)."""

    def run(tmp: Path):
        import numpy as np

        from controllers.base import Physics
        from controllers.dynamics import SamplePlan, load_or_collect
        from maze.files import inject

        plan = SamplePlan(**CACHE_PLAN)
        want = load_or_collect(Physics.default("steel"), plan, tmp / "reference")

        def go():
            with inject(f"kill@{PHASES.index(phase) + 1}"):
                load_or_collect(Physics.default("steel"), plan, tmp / "cache")

        if not _killed(in_child(go)):
            raise RuntimeError("the cache writer was not killed")
        got = load_or_collect(Physics.default("steel"), plan, tmp / "cache")
        return OK if np.array_equal(got.pos, want.pos) else "other samples"

    return run


def full_cache_disk(tmp: Path):
    import numpy as np

    from controllers.base import Physics
    from controllers.dynamics import SamplePlan, load_or_collect
    from maze.files import inject

    plan = SamplePlan(**CACHE_PLAN)
    with inject("enospc@1+"):
        got = load_or_collect(Physics.default("steel"), plan, tmp / "cache")
    want = load_or_collect(Physics.default("steel"), plan, tmp / "reference")
    files = list((tmp / "cache").glob("*")) if (tmp / "cache").exists() else []
    return OK if np.array_equal(got.pos, want.pos) and not files else "left files or other samples"


# ---------------------------------------------------------------------------- concurrency
def _at_next_second() -> None:
    """Sleeps to just after the next whole second, so that processes started now share it."""
    now = time.time()
    time.sleep(1.0 - (now % 1.0) + 0.02)


def concurrent(module: str, overrides: tuple[str, ...], n: int, multirun: bool = False
               ) -> Callable[[Path], Any]:
    """``n`` command lines of ``module`` started in the same second in the same folder (their
    default output folders)."""

    def run(tmp: Path):
        _at_next_second()
        started = time.time()
        codes = at_once(n, lambda: entry(module, *(["-m"] if multirun else []), *overrides,
                                         cwd=tmp))
        if any(codes):
            raise RuntimeError(f"exit statuses {codes}")
        return {"codes": codes, "started": started, "tmp": str(tmp)}

    return run


def separate_runs(n: int) -> Callable[[Any], bool]:
    def accept(value) -> bool:
        tmp = Path(value["tmp"])
        folders = sorted(p.parent for p in (tmp / "outputs" / "run").rglob("metrics.json"))
        want = references()["run_metrics"]
        # (started in one second, they share the time in their names: the suffix parts them)
        return len(folders) == n and len({f.name for f in folders}) == n and all(
            (f / "metrics.json").read_bytes() == want for f in folders)

    return accept


def separate_trainings(n: int) -> Callable[[Any], bool]:
    def accept(value) -> bool:
        tmp = Path(value["tmp"])
        folders = sorted(p.parent for p in (tmp / "outputs" / "train").rglob("result.json"))
        if len(folders) != n or len({f.name for f in folders}) != n:
            return False
        want = {k: v for k, v in references()["train"].items() if k != "export"}
        for f in folders:
            got = train_outcome(f, f / "none.pt")
            got.pop("export")
            if got != want or list((f / "checkpoints").glob(".*.tmp*")):
                return False
        return True

    return accept


def separate_sweeps(n: int, jobs: int) -> Callable[[Any], bool]:
    def accept(value) -> bool:
        tmp = Path(value["tmp"])
        sweeps = [p for p in (tmp / "multirun" / "run").iterdir() if p.is_dir()]
        return len(sweeps) == n and all(
            len(list(s.glob("*/metrics.json"))) == jobs for s in sweeps)

    return accept


def concurrent_heal(n: int) -> Callable[[Path], Any]:
    """``n`` processes read one damaged cache file at once."""

    def run(tmp: Path):
        import numpy as np

        from controllers.base import Physics
        from controllers.dynamics import SamplePlan, load_or_collect

        plan = SamplePlan(**CACHE_PLAN)
        want = load_or_collect(Physics.default("steel"), plan, tmp / "cache")
        (path,) = (tmp / "cache").glob("dynamics-*.npz")
        path.write_bytes(path.read_bytes()[:64])

        def read():
            got = load_or_collect(Physics.default("steel"), plan, tmp / "cache")
            if not np.array_equal(got.pos, want.pos):
                raise RuntimeError("other samples")

        codes = at_once(n, read)
        again = load_or_collect(Physics.default("steel"), plan, tmp / "cache")
        return OK if not any(codes) and np.array_equal(again.pos, want.pos) else codes

    return run


def concurrent_reports(n: int) -> Callable[[Path], Any]:
    """``n`` reports written into one folder at once (each process writes the whole report of
    ``experiments.report``, :func:`experiments.results.write_report`): every file complete."""

    def run(tmp: Path):
        import pandas as pd

        from experiments.results import write_report

        shutil.copytree(references()["root"] / "run", tmp / "sweep" / "0")

        def write():
            write_report([tmp / "sweep"])

        codes = at_once(n, write)
        runs = pd.read_csv(tmp / "sweep" / "results.csv")
        ok = (not any(codes) and list(runs["status"]) == ["ok"]
              and "# Results" in (tmp / "sweep" / "results.md").read_text()
              and not list((tmp / "sweep").glob(".*.tmp*")))
        return OK if ok else codes

    return run


# ---------------------------------------------------------------------------- caches
def damaged_cache(how: str) -> Callable[[Path], Any]:
    """A dynamics cache file damaged in one way: the next reader names it in a warning, moves it
    aside and rebuilds it (the same seeded samples)."""

    def run(tmp: Path):
        import logging

        import numpy as np

        from controllers.base import Physics
        from controllers.dynamics import SamplePlan, load_or_collect

        plan = SamplePlan(**CACHE_PLAN)
        want = load_or_collect(Physics.default("steel"), plan, tmp)
        (path,) = tmp.glob("dynamics-*.npz")
        damage(path, how)
        seen: list[str] = []
        handler = logging.Handler()
        handler.emit = lambda record: seen.append(record.getMessage())
        logger = logging.getLogger("controllers.dynamics")
        logger.addHandler(handler)
        try:
            got = load_or_collect(Physics.default("steel"), plan, tmp)
        finally:
            logger.removeHandler(handler)
        named = any(str(path) in m and "damaged" in m for m in seen)
        healed = np.array_equal(got.pos, want.pos) and path.is_file()
        return OK if named and healed else {"named": named, "healed": healed}

    return run


def damage(path: Path, how: str) -> None:
    """Damages a dynamics cache file: ``cut short``, ``empty``, ``text``, ``a folder``, ``wrong
    shapes``, ``another key``, ``NaN samples`` or ``no meta``."""
    import numpy as np

    if how == "cut short":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "text":
        path.write_text("not a cache\n")
    elif how == "a folder":
        path.unlink()
        path.mkdir()
    else:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        if how == "wrong shapes":
            arrays["pos"] = arrays["pos"][:2]
        elif how == "another key":
            meta = json.loads(str(arrays["meta"]))
            arrays["meta"] = np.array(json.dumps({**meta, "key": "0" * 16}))
        elif how == "NaN samples":
            arrays["pos"] = arrays["pos"].copy()
            arrays["pos"][0, 0, 0] = np.nan
        elif how == "no meta":
            arrays.pop("meta")
        with open(path, "wb") as f:
            np.savez_compressed(f, **arrays)


def unwritable_cache(tmp: Path):
    import numpy as np

    from controllers.base import Physics
    from controllers.dynamics import SamplePlan, load_or_collect

    (tmp / "a-file").write_text("x")
    plan = SamplePlan(**CACHE_PLAN)
    got = load_or_collect(Physics.default("steel"), plan, tmp / "a-file" / "cache")
    want = load_or_collect(Physics.default("steel"), plan, tmp / "reference")
    return OK if np.array_equal(got.pos, want.pos) else "other samples"


def cases(Case, categories: dict[str, str]) -> list:
    """The fault, concurrency and cache cases (``Case`` of :mod:`experiments.bench_robustness`)."""
    F, N, H = categories["faults"], categories["concurrency"], categories["caches"]
    ok = lambda v: v == OK  # noqa: E731
    out = []
    for name, occurrence in TRAIN_FILES:
        for phase in PHASES:
            out.append(Case(F, f"experiments.train killed at {phase} of {name}"
                               + (f" (#{occurrence})" if occurrence > 1 else ""),
                            kill_training(name, occurrence, phase), accept=ok))
    for name, _ in RUN_FILES:
        for phase in PHASES:
            out.append(Case(F, f"experiments.run killed at {phase} of {name}",
                            kill_run(name, phase), accept=ok))
    for name, occurrence in TRAIN_FILES:
        out.append(Case(F, f"experiments.train with a full disk while writing {name}"
                           + (f" (#{occurrence})" if occurrence > 1 else ""),
                        full_disk_training(name, occurrence), ("No space left", name),
                        check=no_result()))
    for name, _ in RUN_FILES:
        out.append(Case(F, f"experiments.run with a full disk while writing {name}",
                        full_disk_run((name, "torn")), ("No space left", name),
                        check=no_result()))
    out.append(Case(F, "experiments.run on a disk that stays full", full_disk_run(None),
                    ("No space left",), check=no_result(expect_error=False)))
    for phase in PHASES:
        out.append(Case(F, f"dynamics cache writer killed at {phase}", kill_cache_write(phase),
                        accept=ok))
    out.append(Case(F, "dynamics cache on a full disk", full_cache_disk, accept=ok))
    out += [
        Case(N, "4 experiments.run started in the same second", concurrent(
            "experiments.run", RUN, 4), accept=separate_runs(4), timeout=120.0),
        Case(N, "4 experiments.train started in the same second", concurrent(
            "experiments.train", TRAIN, 4), accept=separate_trainings(4), timeout=120.0),
        Case(N, "2 sweeps of 2 runs started in the same second", concurrent(
            "experiments.run", (*RUN, "seed=0,1"), 2, multirun=True),
             accept=separate_sweeps(2, 2), timeout=120.0),
        Case(N, "4 processes heal one damaged dynamics cache at once", concurrent_heal(4),
             accept=ok),
        Case(N, "2 experiments.report into one folder at once", concurrent_reports(2),
             accept=ok),
    ]
    for how in ("cut short", "empty", "text", "a folder", "wrong shapes", "another key",
                "NaN samples", "no meta"):
        out.append(Case(H, f"dynamics cache file: {how}", damaged_cache(how), accept=ok))
    out.append(Case(H, "dynamics cache folder that cannot be made", unwritable_cache, accept=ok))
    return out
