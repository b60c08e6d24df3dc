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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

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
