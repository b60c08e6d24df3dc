"""Writes that survive a kill: a file appears complete or not at all.

Every file the project writes as a result (metrics, pictures, checkpoints, replay buffers,
caches) goes through :func:`atomic_file`: the bytes go to a temporary name in the same folder
(``.<stem>.<pid>-<token>.tmp<suffix>``, so two processes never share one), are flushed and
``fsync``-ed, and the temporary file is moved over the target with ``os.replace`` (atomic on
POSIX). A process killed at any moment leaves either the old file or the new one, plus at most a
stray temporary file that :func:`remove_stale_temps` clears. A failed write (a full disk) removes
its temporary file and raises.

Fault injection (for the tests and ``experiments.bench robustness``): each atomic write passes
four *write points*, ``begin`` (nothing written yet), ``torn`` (the temporary file holds half
its bytes), ``written`` (complete, not yet in place) and ``replaced`` (in place). The
environment variable ``LABYRINTH_FAULT`` (or :func:`inject` in-process) acts at the n-th point
counted from 1 in this process:

- ``kill@N``: SIGKILL this process at point N (a real kill: no cleanup, no ``finally``);
- ``crash@N``: raise :class:`SimulatedKill` (a ``BaseException`` that skips the cleanup of the
  write, so the disk is left as a kill leaves it);
- ``enospc@N`` / ``enospc@N+``: raise ``OSError(ENOSPC)`` at point N (``N+``: at every point
  from N on, a disk that stays full); the failing write removes its temporary file;
- ``record=<file>``: append ``N point phase path`` per point to ``<file>`` (to enumerate them).
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import re
import secrets
import signal
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

log = logging.getLogger(__name__)

__all__ = ["FAULT_ENV", "PHASES", "SimulatedKill", "atomic_file", "atomic_write", "inject",
           "remove_stale_temps", "temp_path"]

FAULT_ENV = "LABYRINTH_FAULT"
PHASES = ("begin", "torn", "written", "replaced")
_TOKEN = secrets.token_hex(3)  # per process: two processes with one pid (two hosts) differ too
_TEMP = re.compile(r"^\..*\.(\d+)-[0-9a-f]+\.tmp(\.[^.]*)?$")


class SimulatedKill(BaseException):
    """Raised at an injected ``crash@N`` point: the process "dies" there (no cleanup runs in the
    write that was going on)."""


@dataclass
class _Fault:
    mode: str  # "kill", "crash", "enospc" or "record"
    at: int = 0
    onwards: bool = False
    record: Path | None = None


_state: dict[str, Any] = {"count": 0, "fault": None, "spec": None}


def _parse(spec: str) -> _Fault | None:
    spec = spec.strip()
    if not spec:
        return None
    if spec.startswith("record="):
        return _Fault("record", record=Path(spec.split("=", 1)[1]))
    mode, sep, at = spec.partition("@")
    onwards = at.endswith("+")
    at = at.rstrip("+")
    if mode not in ("kill", "crash", "enospc") or not sep or not at.isdigit() or int(at) < 1:
        raise ValueError(f"{FAULT_ENV}={spec!r}: expected kill@N, crash@N, enospc@N, enospc@N+ "
                         f"or record=<file> (N >= 1)")
    return _Fault(mode, int(at), onwards)


def _fault() -> _Fault | None:
    if _state["fault"] is not None:
        return _state["fault"]
    spec = os.environ.get(FAULT_ENV, "")
    if spec != _state["spec"]:
        _state["spec"], _state["env_fault"] = spec, _parse(spec)
    return _state.get("env_fault")


@contextlib.contextmanager
def inject(spec: str) -> Iterator[None]:
    """Injects a fault (``LABYRINTH_FAULT`` syntax) into this process's writes for the block;
    the point count restarts at 0."""
    old = _state["fault"], _state["count"]
    _state["fault"], _state["count"] = _parse(spec), 0
    try:
        yield
    finally:
        _state["fault"], _state["count"] = old


def _point(path: Path, phase: str, tmp: Path | None) -> None:
    """One write point: counts it and applies an injected fault."""
    fault = _fault()
    if fault is None:
        return
    _state["count"] += 1
    n = _state["count"]
    if fault.mode == "record":
        with open(fault.record, "a", encoding="utf-8") as f:
            f.write(f"{n} {path.name} {phase} {path}\n")
        return
    if n != fault.at and not (fault.onwards and n > fault.at):
        return
    if phase == "torn" and tmp is not None and tmp.exists():
        os.truncate(tmp, tmp.stat().st_size // 2)  # half the bytes reached the disk
    if fault.mode == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if fault.mode == "crash":
        raise SimulatedKill(f"injected kill at write point {n} ({phase} {path})")
    raise OSError(errno.ENOSPC, f"No space left on device (injected at write point {n}, "
                                f"{phase})")


def temp_path(path: str | Path) -> Path:
    """The temporary name of ``path`` for this process: same folder, hidden, same suffix (so that
    writers which choose a format by extension still work)."""
    path = Path(path)
    return path.with_name(f".{path.stem}.{os.getpid()}-{_TOKEN}.tmp{path.suffix}")


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_file(path: str | Path, mode: str = "wb", *, by_name: bool = False,
                encoding: str | None = None) -> Iterator[Any]:
    """Opens a temporary file for ``path``; on a clean exit it is synced and moved into place.

    Args:
        path: the target file.
        mode: ``"wb"`` or ``"w"`` (text, ``encoding`` default UTF-8).
        by_name: yield the temporary *path* instead of an open file, for writers that open
            files themselves (video writers, ``savefig`` by name); they must create it.
        encoding: text encoding for ``mode="w"``.

    Raises:
        OSError: the write failed (a full disk, a read-only folder); the target is unchanged and
            the temporary file removed.
    """
    path = Path(path)
    tmp = temp_path(path)
    f: IO | None = None
    try:
        _point(path, "begin", None)
        if by_name:
            yield tmp
        else:
            f = open(tmp, mode, encoding=encoding or ("utf-8" if "b" not in mode else None))
            yield f
            f.flush()
        _point(path, "torn", tmp)
        if f is not None:
            os.fsync(f.fileno())
            f.close()
        elif tmp.exists():
            with open(tmp, "rb") as g:
                os.fsync(g.fileno())
        if not tmp.exists():
            raise FileNotFoundError(f"{path}: the writer did not create its temporary file {tmp}")
        _point(path, "written", tmp)
        os.replace(tmp, path)
    except Exception as err:
        if f is not None and not f.closed:
            with contextlib.suppress(OSError):
                f.close()
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(err, OSError) and not getattr(err, "_names_target", False):
            # A failed write() names no file; name the result that could not be written.
            named = type(err)(err.errno, f"{err.strerror or err} (writing {path})") \
                if err.errno is not None else OSError(f"{err} (writing {path})")
            named._names_target = True
            raise named from err
        raise
    _fsync_dir(path.parent)
    _point(path, "replaced", None)


def atomic_write(path: str | Path, data: bytes | str) -> Path:
    """Writes ``data`` (bytes, or text as UTF-8) to ``path`` atomically; returns ``path``."""
    with atomic_file(path, "wb") as f:
        f.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)


def remove_stale_temps(folder: str | Path) -> list[Path]:
    """Removes the temporary files of :func:`atomic_file` in ``folder`` whose process is gone
    (left by a kill); returns them."""
    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for p in folder.glob(".*.tmp*"):
        match = _TEMP.match(p.name)
        if match is None:
            continue
        pid = int(match.group(1))
        if pid == os.getpid() or _alive(pid):
            continue
        with contextlib.suppress(OSError):
            p.unlink()
            removed.append(p)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
