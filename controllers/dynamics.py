"""Learning the board's dynamics from random commands, without a model (reference, 4.2.2).

From random states on the empty ``open`` layout, random tilt commands are held for 75 control
steps each; the ball positions and board tilts are recorded as an env observation would show them.
The knn and pid controllers cluster the (acceleration, command) pairs of these samples; the mpc
controller fits a linear model to them by least squares.

Sampling runs on a :class:`maze.board.Board` directly (no gym layer) and is cached as ``.npz``
under ``$LABYRINTH_CACHE`` (default ``~/.cache/labyrinth-agent``), keyed by a hash of the physics
(ball preset values, actuator, gains, dt, substeps, ...) and the sampling plan, so that a new ball
is learnt once, in seconds, and reused afterwards.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.base import Physics
from maze.files import atomic_file

logger = logging.getLogger(__name__)

CACHE_ENV = "LABYRINTH_CACHE"
FORMAT_VERSION = 1


def cache_dir() -> Path:
    """The cache folder: ``$LABYRINTH_CACHE`` or ``~/.cache/labyrinth-agent``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else Path.home() / ".cache" / "labyrinth-agent"


@dataclass(frozen=True)
class SamplePlan:
    """How the random commands are drawn.

    Attributes:
        n_commands: random commands (the reference used 1500 to 2000).
        hold_steps: control steps each command is held (reference: 75 steps of 10 ms).
        max_tilt_deg: commands and start tilts are uniform in +-this, degrees.
        margin: a sample counts only while the ball centre keeps this much more than its radius
            from every wall, m (wall contacts are not the board's dynamics).
        settle_steps: steps after a command change left out of the (acceleration, command) pairs,
            while the board is still turning towards the command.
        seed: seed of the sampling generator.
    """

    n_commands: int = 1500
    hold_steps: int = 75
    max_tilt_deg: float = 8.0
    margin: float = 0.002
    settle_steps: int = 10
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_commands < 1 or self.hold_steps < 4:
            raise ValueError(
                f"need n_commands >= 1 and hold_steps >= 4, got {self.n_commands}, "
                f"{self.hold_steps}"
            )
        if not 0 < self.max_tilt_deg <= 10:
            raise ValueError(f"max_tilt_deg must be in (0, 10], got {self.max_tilt_deg}")
        if not 0 <= self.settle_steps < self.hold_steps - 2:
            raise ValueError(
                f"settle_steps must be in [0, hold_steps - 2), got {self.settle_steps}")


@dataclass(frozen=True)
class Samples:
    """Recorded rollouts: ``C`` commands held for ``T`` steps each.

    Attributes:
        pos: ``(C, T + 1, 2)`` ball positions, m (index 0 before the command).
        tilt: ``(C, T + 1, 2)`` board tilts, rad.
        command: ``(C, 2)`` commanded tilts, rad.
        clear: ``(C, T + 1)`` bool, the ball is clear of every wall.
        dt: control period, s.
        settle_steps: see :class:`SamplePlan`.
        key: the physics / plan hash the samples belong to.
    """

    pos: np.ndarray
    tilt: np.ndarray
    command: np.ndarray
    clear: np.ndarray
    dt: float
    settle_steps: int
    key: str

    def quads(self) -> np.ndarray:
        """``(N, 4)`` rows ``(acc_x, acc_y, cmd_x, cmd_y)``: m/s^2 and rad (reference, 4.2.2).

        Accelerations are central second differences of positions, kept where the ball is clear
        of walls on all three positions and the board had ``settle_steps`` to follow the command.
        """
        p, ok = self.pos, self.clear
        acc = (p[:, 2:] - 2.0 * p[:, 1:-1] + p[:, :-2]) / self.dt**2  # at steps 1 .. T-1
        keep = ok[:, 2:] & ok[:, 1:-1] & ok[:, :-2]
        keep[:, : max(self.settle_steps - 1, 0)] = False
        cmd = np.broadcast_to(self.command[:, None, :], acc.shape)
        return np.concatenate([acc[keep], cmd[keep]], axis=1)

    def transitions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-axis transitions for system identification, both axes pooled.

        The state ``(p, v, tilt)`` is estimated exactly as a controller reads it from an
        observation (``controllers.base.read_state``).

        Returns:
            ``x (N, 3)``, ``u (N,)`` and ``x_next (N, 3)``; m, m/s, rad.
        """
        p, t, dt = self.pos, self.tilt, self.dt
        vel = (3.0 * p[:, 2:] - 4.0 * p[:, 1:-1] + p[:, :-2]) / (2.0 * dt)  # at steps 2 .. T
        x = np.stack([p[:, 2:], vel, t[:, 2:]], axis=-1)  # (C, T-1, 2, 3)
        ok = self.clear[:, 2:] & self.clear[:, 1:-1] & self.clear[:, :-2]
        now, nxt = x[:, :-1], x[:, 1:]
        keep = ok[:, :-1] & ok[:, 1:]
        u = np.broadcast_to(self.command[:, None, :], now.shape[:3])
        xs = now[keep].reshape(-1, 3)
        xn = nxt[keep].reshape(-1, 3)
        return xs, u[keep].reshape(-1), xn


def collect(physics: Physics, plan: SamplePlan) -> Samples:
    """Run the random-command rollouts on a fresh board on the ``open`` layout.

    A rollout continues from where the previous one left the ball when the ball is well inside the
    box; otherwise the ball restarts at rest at a random point with a random tilt.
    """
    from maze.board import Board
    from maze.layout import Maze

    maze = Maze.named("open")
    rng = np.random.default_rng(plan.seed)
    board = Board(maze, **physics.board_kwargs())
    try:
        geometry = maze.geometry
        radius = physics.radius
        w, h = maze.size_m
        inner = np.array([w / 2 - maze.cell_size, h / 2 - maze.cell_size])  # open: 1-cell rim
        lim = math.radians(min(plan.max_tilt_deg, math.degrees(physics.max_angle)))

        def wall_gap(xy: np.ndarray) -> np.ndarray:
            return geometry.wall_distance(xy) - radius

        def restart() -> None:
            xy = rng.uniform(-1, 1, size=2) * (inner - radius - 0.01)
            board.reset(xy, tilt=rng.uniform(-lim, lim, size=2))

        c, t_len = plan.n_commands, plan.hold_steps
        pos = np.zeros((c, t_len + 1, 2))
        tilt = np.zeros((c, t_len + 1, 2))
        clear = np.zeros((c, t_len + 1), dtype=bool)
        command = rng.uniform(-lim, lim, size=(c, 2))
        restart()
        for i in range(c):
            if float(wall_gap(board.ball_position())) < 0.03 or board.ball_height() < 0.5 * radius:
                restart()
            board.set_command(command[i])
            pos[i, 0], tilt[i, 0] = board.ball_position(), board.tilt()
            for k in range(1, t_len + 1):
                board.step()
                pos[i, k], tilt[i, k] = board.ball_position(), board.tilt()
            gap = wall_gap(pos[i])
            # Once the ball has touched a wall its motion is no longer free rolling.
            touched = np.cumsum(gap < plan.margin) > 0
            clear[i] = ~touched
    finally:
        board.close()
    return Samples(pos, tilt, command, clear, physics.dt, plan.settle_steps,
                   physics.key(**_plan_fields(plan)))


def _plan_fields(plan: SamplePlan) -> dict:
    return {f"plan_{k}": v for k, v in plan.__dict__.items()}


def load_or_collect(physics: Physics, plan: SamplePlan | None = None,
                    directory: str | Path | None = None) -> Samples:
    """The samples for ``physics`` from the cache, collected and cached when missing.

    A cache file that cannot be read or does not hold what its name promises (cut short,
    overwritten, arrays of other shapes) is named in a warning, moved aside
    (``<name>.damaged-<pid>``) and rebuilt; a cache folder that cannot be written costs only
    the caching (a warning), never the run.

    Args:
        physics: the board's physics (the cache key hashes them with the plan).
        plan: the sampling plan; default :class:`SamplePlan()`.
        directory: cache folder; default :func:`cache_dir`.
    """
    plan = plan if plan is not None else SamplePlan()
    key = physics.key(**_plan_fields(plan))
    folder = Path(directory) if directory is not None else cache_dir()
    path = folder / f"dynamics-{key}.npz"
    if path.exists():
        try:
            samples = _read_cache(path, key, plan)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            aside = _move_aside(path)
            logger.warning("dynamics cache %s is damaged (%s: %s); %s and rebuilding it", path,
                           type(exc).__name__, str(exc).splitlines()[0] if str(exc) else "",
                           f"moved it aside to {aside.name}" if aside else "removing it")
        else:
            if samples is not None:
                logger.info("dynamics samples from cache %s", path)
                return samples
    logger.info("collecting dynamics samples (%d commands x %d steps) for %s",
                plan.n_commands, plan.hold_steps, key)
    samples = collect(physics, plan)
    meta = {"key": key, "version": FORMAT_VERSION, "dt": samples.dt,
            "settle_steps": samples.settle_steps, "physics": physics.ball_dict,
            "actuator": physics.actuator}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_file(path, "wb") as f:
            np.savez_compressed(f, pos=samples.pos, tilt=samples.tilt, command=samples.command,
                                clear=samples.clear, meta=np.array(json.dumps(meta)))
    except OSError as exc:  # a full disk or a read-only cache: the run goes on uncached
        logger.warning("could not cache the dynamics samples in %s (%s); they will be collected "
                       "again next time", path, exc)
    return samples


def _read_cache(path: Path, key: str, plan: SamplePlan) -> Samples | None:
    """The samples in a cache file; None for a file of another format version (rebuilt).

    Raises:
        ValueError, KeyError, OSError, EOFError, zipfile.BadZipFile: a damaged file.
    """
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a folder")
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        if not isinstance(meta, dict):
            raise ValueError("its meta entry is not a mapping")
        if meta.get("version") != FORMAT_VERSION:
            logger.info("dynamics cache %s has format version %r; rebuilding it", path,
                        meta.get("version"))
            return None
        if meta.get("key") != key:
            raise ValueError(f"it holds the samples of key {meta.get('key')!r}")
        arrays = {name: np.asarray(data[name]) for name in ("pos", "tilt", "command", "clear")}
    c, t = plan.n_commands, plan.hold_steps + 1
    shapes = {"pos": (c, t, 2), "tilt": (c, t, 2), "command": (c, 2), "clear": (c, t)}
    for name, shape in shapes.items():
        a = arrays[name]
        if a.shape != shape:
            raise ValueError(f"{name} has shape {a.shape}, the plan needs {shape}")
        if name != "clear" and not np.all(np.isfinite(a)):
            raise ValueError(f"{name} holds values that are not finite")
    return Samples(arrays["pos"], arrays["tilt"], arrays["command"],
                   arrays["clear"].astype(bool), float(meta["dt"]), int(meta["settle_steps"]),
                   key)


def _move_aside(path: Path) -> Path | None:
    """Moves a damaged cache file out of the way; None when another process already did (or
    it could only be removed)."""
    aside = path.with_name(f"{path.name}.damaged-{os.getpid()}")
    try:
        os.replace(path, aside)
        return aside
    except FileNotFoundError:
        return None
    except OSError:
        if path.is_dir():
            import shutil

            shutil.rmtree(path, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                path.unlink()
        return None
