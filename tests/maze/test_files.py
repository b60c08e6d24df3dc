"""Atomic writes and their fault injection (maze/files.py)."""

from __future__ import annotations

import os
import signal

import pytest

from maze.files import (
    SimulatedKill,
    atomic_file,
    atomic_write,
    inject,
    remove_stale_temps,
    temp_path,
)


def test_a_write_appears_whole_and_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "a.json"
    atomic_write(target, "old")
    atomic_write(target, "new content")
    assert target.read_text() == "new content"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_temporary_names_are_hidden_per_process_and_keep_the_suffix(tmp_path):
    tmp = temp_path(tmp_path / "trajectory.png")
    assert tmp.parent == tmp_path and tmp.name.startswith(".trajectory.")
    assert f".{os.getpid()}-" in tmp.name and tmp.suffix == ".png"


@pytest.mark.parametrize("at", [1, 2, 3])
def test_a_kill_before_the_replace_keeps_the_old_file(tmp_path, at):
    target = tmp_path / "last.pt"
    atomic_write(target, b"generation 1")
    with inject(f"crash@{at}"), pytest.raises(SimulatedKill):
        atomic_write(target, b"generation 2, longer")
    assert target.read_bytes() == b"generation 1"  # begin, torn or written: the old one
    remove_stale_temps(tmp_path)  # (a live process's temporary file is kept)
    assert len(list(tmp_path.iterdir())) == (1 if at == 1 else 2)


def test_a_kill_after_the_replace_keeps_the_new_file(tmp_path):
    target = tmp_path / "last.pt"
    atomic_write(target, b"generation 1")
    with inject("crash@4"), pytest.raises(SimulatedKill):
        atomic_write(target, b"generation 2")
    assert target.read_bytes() == b"generation 2"


def test_a_full_disk_names_the_file_and_removes_the_temporary_one(tmp_path):
    target = tmp_path / "metrics.json"
    atomic_write(target, "complete")
    with inject("enospc@2"), pytest.raises(OSError, match=f"No space left.*{target}") as err:
        with atomic_file(target, "w") as f:
            f.write("x" * 1000)
    assert err.value.errno == 28
    assert target.read_text() == "complete" and len(list(tmp_path.iterdir())) == 1


def test_a_real_kill_leaves_a_temporary_file_that_is_cleared_later(tmp_path):
    target = tmp_path / "replay.npz"
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            with inject("kill@2"):
                atomic_write(target, b"x" * 10000)
        finally:
            os._exit(3)
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    left = list(tmp_path.iterdir())
    assert not target.exists() and len(left) == 1 and left[0].stat().st_size == 5000
    assert remove_stale_temps(tmp_path) == left and not list(tmp_path.iterdir())


def test_the_write_points_are_counted_and_recorded(tmp_path):
    record = tmp_path / "points.txt"
    with inject(f"record={record}"):
        atomic_write(tmp_path / "a", "1")
        atomic_write(tmp_path / "b", "2")
    lines = [ln.split()[:3] for ln in record.read_text().splitlines()]
    assert lines == [[str(i + 1), name, phase] for i, (name, phase) in enumerate(
        (n, p) for n in "ab" for p in ("begin", "torn", "written", "replaced"))]


@pytest.mark.parametrize("spec", ["kill", "kill@0", "boom@3", "enospc@x"])
def test_a_bad_fault_spec_is_named(spec):
    with pytest.raises(ValueError, match="LABYRINTH_FAULT"):
        with inject(spec):
            pass
