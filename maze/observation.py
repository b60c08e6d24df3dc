"""The layout of the env's observation vector: the one owner of what sits where.

``observation`` (reference, section 4.2.4) is, oldest first::

    [0 : 2h]        ball (x, y) at t-h+1 .. t          metres, board frame
    [2h : 4h]       board tilt (tx, ty) at t-h+1 .. t   radians (tx > 0 rolls the ball to +x)
    [4h : ...]      named extra blocks, in order        (e.g. "map": the free-space map)

with ``h = history`` entries ``dt`` seconds apart. Everything that reads an observation (the
controllers' state estimate, the learned policy's input features, the camera wrapper that
rewrites the ball's positions, checkpoints that must fit their env) asks an :class:`ObsLayout`
for its slices instead of counting entries by hand, and a checkpoint records the layout it was
trained on (:meth:`ObsLayout.as_dict`) so that a policy is never fed another one
(:meth:`ObsLayout.check_same`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from maze.constants import STEEL_BALL_RADIUS

HISTORY = 4  # ball positions and board tilts kept (reference, section 4.2.4)
DT = 0.01  # s between two entries of the history: one env step


@dataclass(frozen=True)
class ObsLayout:
    """Where the parts of an observation vector sit.

    Attributes:
        history: ball positions (and tilts) kept, oldest first.
        dt: seconds between two of them (the env's control period).
        extras: ``((name, size), ...)`` further blocks after the tilts, in order.
    """

    history: int = HISTORY
    dt: float = DT
    extras: tuple[tuple[str, int], ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.history, bool) or int(self.history) != self.history \
                or self.history < 2:
            raise ValueError(f"observation history must be an integer >= 2, got "
                             f"{self.history!r}")
        if not (isinstance(self.dt, int | float | np.number) and math.isfinite(self.dt)
                and self.dt > 0):
            raise ValueError(f"observation dt must be a positive number of seconds, got "
                             f"{self.dt!r}")
        extras = tuple((str(n), int(k)) for n, k in self.extras)
        names = [n for n, _ in extras]
        if len(set(names)) != len(names) or any(n in ("positions", "tilts") for n in names):
            raise ValueError(f"observation extras need distinct names other than positions "
                             f"and tilts, got {names}")
        if any(k < 0 for _, k in extras):
            raise ValueError(f"observation extras need sizes >= 0, got {extras}")
        object.__setattr__(self, "history", int(self.history))
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "extras", extras)

    # ------------------------------------------------------------------ slices
    @property
    def core(self) -> int:
        """Entries of the positions and tilts (``4 * history``)."""
        return 4 * self.history

    @property
    def size(self) -> int:
        """Entries of the whole vector."""
        return self.core + sum(k for _, k in self.extras)

    def slice(self, name: str) -> slice:
        """The slice of block ``name``: ``positions``, ``tilts``, ``ball`` (the newest
        position), ``tilt`` (the newest tilt) or an extra block.

        Raises:
            KeyError: no such block (the known ones named).
        """
        h = self.history
        fixed = {"positions": slice(0, 2 * h), "tilts": slice(2 * h, 4 * h),
                 "ball": slice(2 * h - 2, 2 * h), "tilt": slice(4 * h - 2, 4 * h)}
        if name in fixed:
            return fixed[name]
        start = self.core
        for n, k in self.extras:
            if n == name:
                return slice(start, start + k)
            start += k
        raise KeyError(f"the observation has no block {name!r}; it has "
                       f"{', '.join([*fixed, *(n for n, _ in self.extras)])}")

    def positions(self, obs) -> np.ndarray:
        """``(..., history, 2)`` ball positions, oldest first, metres."""
        v = self._vector(obs)
        return v[..., self.slice("positions")].reshape(*v.shape[:-1], self.history, 2)

    def tilts(self, obs) -> np.ndarray:
        """``(..., history, 2)`` board tilts, oldest first, radians."""
        v = self._vector(obs)
        return v[..., self.slice("tilts")].reshape(*v.shape[:-1], self.history, 2)

    def velocities(self, obs) -> np.ndarray:
        """``(..., history - 1, 2)`` ball velocities by finite differences, oldest first, m/s."""
        p = self.positions(obs)
        return (p[..., 1:, :] - p[..., :-1, :]) / self.dt

    def block(self, obs, name: str) -> np.ndarray:
        """The entries of one block, ``(..., size)``."""
        return self._vector(obs)[..., self.slice(name)]

    def _vector(self, obs) -> np.ndarray:
        v = np.asarray(obs, dtype=np.float64)
        if v.shape[-1] < self.core:
            raise ValueError(f"observation has {v.shape[-1]} entries, the layout needs at least "
                             f"{self.core} (history {self.history}: positions and tilts)")
        return v

    # ------------------------------------------------------------------ records
    def as_dict(self) -> dict:
        """Plain values for checkpoints and task cards."""
        return {"history": self.history, "dt": self.dt,
                "extras": [[n, k] for n, k in self.extras]}

    @classmethod
    def from_dict(cls, d: Mapping) -> ObsLayout:
        """The layout of :meth:`as_dict`.

        Raises:
            ValueError: a malformed record (its problem named).
        """
        if not isinstance(d, Mapping):
            raise ValueError(f"an observation layout record must be a mapping, got {d!r}")
        unknown = set(d) - {"history", "dt", "extras"}
        if unknown:
            raise ValueError(f"observation layout: unknown key(s) {sorted(unknown)}")
        extras: Sequence = d.get("extras") or ()
        try:
            ex = tuple((str(n), int(k)) for n, k in extras)
        except (TypeError, ValueError):
            raise ValueError(f"observation layout: extras must be (name, size) pairs, got "
                             f"{extras!r}") from None
        return cls(history=d.get("history", HISTORY), dt=d.get("dt", DT), extras=ex)

    def differences(self, other: ObsLayout) -> list[str]:
        """What differs from ``other``, in words (empty when they are the same)."""
        out = []
        if self.history != other.history:
            out.append(f"history {self.history} vs {other.history}")
        if not math.isclose(self.dt, other.dt, rel_tol=1e-9, abs_tol=1e-12):
            out.append(f"control period {self.dt:g} s vs {other.dt:g} s")
        if self.extras != other.extras:
            show = lambda e: ", ".join(f"{n}[{k}]" for n, k in e) or "none"  # noqa: E731
            out.append(f"extra blocks {show(self.extras)} vs {show(other.extras)}")
        return out

    def check_same(self, other: ObsLayout, what: str = "the policy",
                   against: str = "the env") -> None:
        """Raises a ValueError naming every difference between ``self`` (``what``'s layout) and
        ``other`` (``against``'s)."""
        diff = self.differences(other)
        if diff:
            raise ValueError(f"{what} was made for another observation than {against}'s: "
                             f"{'; '.join(diff)}")


# ====================================================================== local geometry
# What the ball "sees" of the board around it, as extra observation blocks. Each block's name
# carries the parameter that changes its meaning (the ray range, the patch's cell), so that an
# observation layout of another range or cell differs by name, and its size carries the count.
WALL_RAYS = "wall_rays"
HOLE_RAYS = "hole_rays"
PATCH_WALLS = "patch_walls"
PATCH_HOLES = "patch_holes"
_SENSING_BLOCK = re.compile(r"^(wall_rays|hole_rays|patch_walls|patch_holes)\((\d+(?:\.\d+)?)mm\)$")


@dataclass(frozen=True)
class Sensing:
    """The local geometry around the ball as observation blocks (exact on the board's shapes).

    - ``rays`` directions ``2 pi i / rays`` (world frame, ``+x`` first, counter-clockwise), each
      with two entries: how far the ball centre can move along it before the ball touches a wall
      or the frame (walls grown by the ball's radius: a rounded rectangle, exactly), and before
      its centre is over a hole (the ball falls once it is). Both capped at ``ray_range``;
      0 when already touching or over it. Blocks ``wall_rays(<range>mm)`` and
      ``hole_rays(<range>mm)`` of ``rays`` entries, metres.
    - an egocentric ``patch x patch`` grid of cells of ``patch_cell`` metres centred on the
      ball (world-aligned, row 0 at the top, i.e. ``+y``): 1 where the ball centre would touch a
      wall or lie outside the playing area, and (second block) 1 where it would be over a hole,
      else 0, at each cell's centre. Blocks ``patch_walls(<cell>mm)`` and
      ``patch_holes(<cell>mm)`` of ``patch**2`` entries.

    Args:
        rays: ray directions (0: no rays).
        ray_range: m, the cap of a ray's distance.
        patch: cells per side of the patch (0: no patch; odd, so the ball sits at a centre).
        patch_cell: m, the patch's cell.
        ball_radius: m, the ball whose centre moves (walls are grown by it).
    """

    rays: int = 0
    ray_range: float = 0.05
    patch: int = 0
    patch_cell: float = 0.004
    ball_radius: float = STEEL_BALL_RADIUS

    def __post_init__(self) -> None:
        for key in ("rays", "patch"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
                raise ValueError(f"sensing.{key} must be an integer >= 0, got {v!r}")
        if self.patch and self.patch % 2 == 0:
            raise ValueError(f"sensing.patch must be odd (the ball at a cell's centre), got "
                             f"{self.patch}")
        for key in ("ray_range", "patch_cell", "ball_radius"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | float | np.number) or \
                    not math.isfinite(v) or v <= 0:
                raise ValueError(f"sensing.{key} must be a positive number of metres, got {v!r}")
        object.__setattr__(self, "rays", int(self.rays))
        object.__setattr__(self, "patch", int(self.patch))
        for key in ("ray_range", "patch_cell", "ball_radius"):
            object.__setattr__(self, key, float(getattr(self, key)))

    @classmethod
    def from_config(cls, cfg: Mapping | None, ball_radius: float = STEEL_BALL_RADIUS
                    ) -> Sensing | None:
        """A sensing from a plain dict (``rays``, ``ray_range``, ``patch``, ``patch_cell``), or
        None for None / an empty dict / one that senses nothing.

        Raises:
            ValueError: an unknown key or a bad value (named).
        """
        if cfg is None:
            return None
        if not isinstance(cfg, Mapping):
            raise ValueError(f"sensing must be a dict (rays, ray_range, patch, patch_cell), got "
                             f"{cfg!r}")
        unknown = set(cfg) - {"rays", "ray_range", "patch", "patch_cell"}
        if unknown:
            raise ValueError(f"sensing: unknown key(s) {sorted(unknown)}; known: rays, "
                             f"ray_range, patch, patch_cell")
        s = cls(ball_radius=ball_radius, **dict(cfg))
        return s if s.rays or s.patch else None

    @classmethod
    def from_layout(cls, layout: ObsLayout, ball_radius: float = STEEL_BALL_RADIUS
                    ) -> Sensing | None:
        """The sensing whose blocks a layout holds (None when it holds none).

        Raises:
            ValueError: sensing blocks that do not fit together (other ranges of the two ray
                blocks, a patch size that is not a square).
        """
        found: dict[str, tuple[float, int]] = {}
        for name, size in layout.extras:
            m = _SENSING_BLOCK.match(name)
            if m:
                found[m.group(1)] = (float(m.group(2)) / 1000.0, int(size))
        if not found:
            return None
        kw: dict[str, Any] = {}
        rays = {found[k] for k in (WALL_RAYS, HOLE_RAYS) if k in found}
        if rays:
            if len(rays) != 1 or len([k for k in (WALL_RAYS, HOLE_RAYS) if k in found]) != 2:
                raise ValueError(f"observation layout: wall and hole rays must come together "
                                 f"with one range and count, got {sorted(found.items())}")
            (rng, n), = rays
            kw.update(rays=n, ray_range=rng)
        patches = {found[k] for k in (PATCH_WALLS, PATCH_HOLES) if k in found}
        if patches:
            (cell, n), = patches if len(patches) == 1 else (None, None)
            side = math.isqrt(n) if n is not None else 0
            if len(patches) != 1 or side * side != n:
                raise ValueError(f"observation layout: patch blocks must be one square grid, "
                                 f"got {sorted(found.items())}")
            kw.update(patch=side, patch_cell=cell)
        return cls(ball_radius=ball_radius, **kw)

    # ------------------------------------------------------------------ blocks
    def extras(self) -> tuple[tuple[str, int], ...]:
        """The ``(name, size)`` observation blocks, in order."""
        out: list[tuple[str, int]] = []
        if self.rays:
            mm = f"{self.ray_range * 1000:g}mm"
            out += [(f"{WALL_RAYS}({mm})", self.rays), (f"{HOLE_RAYS}({mm})", self.rays)]
        if self.patch:
            mm = f"{self.patch_cell * 1000:g}mm"
            out += [(f"{PATCH_WALLS}({mm})", self.patch ** 2),
                    (f"{PATCH_HOLES}({mm})", self.patch ** 2)]
        return tuple(out)

    @property
    def size(self) -> int:
        return sum(k for _, k in self.extras())

    def directions(self) -> np.ndarray:
        """``(rays, 2)`` unit directions of the rays."""
        a = 2.0 * np.pi * np.arange(self.rays) / max(self.rays, 1)
        return np.stack([np.cos(a), np.sin(a)], axis=1)

    def offsets(self) -> np.ndarray:
        """``(patch**2, 2)`` cell centres of the patch relative to the ball, row-major from the
        top-left (``-x``, ``+y``)."""
        k = (np.arange(self.patch) - (self.patch - 1) / 2.0) * self.patch_cell
        xs, ys = np.meshgrid(k, k[::-1])
        return np.stack([xs.ravel(), ys.ravel()], axis=1)

    def features(self, geometry, ball_xy) -> np.ndarray:
        """All blocks for a ball at ``ball_xy`` (``(2,)`` m) on ``geometry`` (a
        :class:`maze.geometry.Geometry`), float64 ``(size,)`` in the order of :meth:`extras`."""
        p = np.asarray(ball_xy, dtype=np.float64).reshape(2)
        parts = []
        if self.rays:
            walls, holes = ray_distances(geometry, p, self.directions(), self.ball_radius)
            parts += [np.minimum(walls, self.ray_range), np.minimum(holes, self.ray_range)]
        if self.patch:
            pts = p + self.offsets()
            blocked = ~geometry.contains(pts) | (geometry.wall_distance(pts) < self.ball_radius)
            parts += [blocked.astype(np.float64), (geometry.hole_at(pts) >= 0).astype(np.float64)]
        return np.concatenate(parts) if parts else np.zeros(0)


def _ray_boxes(p: np.ndarray, u: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``(R, K)`` distance along unit rays ``u (R, 2)`` from ``p (2,)`` to where they enter boxes
    ``(K, 4)`` (slab method; 0 inside a box, inf where a ray misses)."""
    if len(boxes) == 0:
        return np.full((len(u), 0), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        lo, hi = [], []
        for axis in (0, 1):
            d = u[:, axis:axis + 1]
            a = (boxes[None, :, axis] - p[axis]) / d
            b = (boxes[None, :, axis + 2] - p[axis]) / d
            inside = (boxes[None, :, axis] <= p[axis]) & (p[axis] <= boxes[None, :, axis + 2])
            par = d == 0  # parallel to the slab: all or nothing
            lo.append(np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(a, b)))
            hi.append(np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(a, b)))
    t_in = np.maximum(lo[0], lo[1])
    t_out = np.minimum(hi[0], hi[1])
    hit = (t_in <= t_out) & (t_out >= 0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


def _ray_circles(p: np.ndarray, u: np.ndarray, centres: np.ndarray, radii: np.ndarray
                 ) -> np.ndarray:
    """``(R, N)`` distance along unit rays ``u (R, 2)`` from ``p`` to where they enter discs
    (0 inside a disc, inf where a ray misses)."""
    if len(centres) == 0:
        return np.full((len(u), 0), np.inf)
    f = p[None, :] - centres  # (N, 2)
    b = u @ f.T  # (R, N)
    c = (f ** 2).sum(axis=1)[None, :] - radii[None, :] ** 2
    disc = b * b - c
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    hit = (disc >= 0) & (t >= 0)
    return np.where(c <= 0, 0.0, np.where(hit, t, np.inf))


def ray_distances(geometry, xy, directions, ball_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact free distances along rays from a ball centre, uncapped.

    Args:
        geometry: the board (:class:`maze.geometry.Geometry`).
        xy: ``(2,)`` the ball centre, m.
        directions: ``(R, 2)`` unit ray directions.
        ball_radius: m.

    Returns:
        ``(walls, holes)``, each ``(R,)`` metres: how far the centre moves before the ball
        touches a wall or the frame (each rectangle grown by the radius: two grown boxes and
        four corner discs), and before the centre enters a hole's disc or pit (inf: none on the
        ray).
    """
    p = np.asarray(xy, dtype=np.float64).reshape(2)
    u = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    r = float(ball_radius)
    boxes = np.concatenate([np.asarray(geometry.walls, dtype=np.float64).reshape(-1, 4),
                            geometry.frame()])
    grow_x = boxes + np.array([-r, 0.0, r, 0.0])
    grow_y = boxes + np.array([0.0, -r, 0.0, r])
    corners = np.concatenate([boxes[:, [0, 1]], boxes[:, [0, 3]], boxes[:, [2, 1]],
                              boxes[:, [2, 3]]])
    walls = np.concatenate([_ray_boxes(p, u, grow_x), _ray_boxes(p, u, grow_y),
                            _ray_circles(p, u, corners, np.full(len(corners), r))], axis=1)
    holes_a = np.asarray(geometry.holes, dtype=np.float64).reshape(-1, 3)
    holes = np.concatenate([_ray_circles(p, u, holes_a[:, :2], holes_a[:, 2]),
                            _ray_boxes(p, u, np.asarray(geometry.pits, dtype=np.float64
                                                        ).reshape(-1, 4))], axis=1)
    inf = np.full(len(u), np.inf)
    return (walls.min(axis=1) if walls.shape[1] else inf,
            holes.min(axis=1) if holes.shape[1] else inf)
