"""Physics that is not the nominal one: named perturbations of the board, the ball and the camera.

A real labyrinth differs from the simulated one in many small ways: the plate is not level and
not flat, the motors lag and have play, the ball is a little bigger or heavier, the camera is
late and noisy. Each of those is a named entry of a ``perturb`` dict::

    env = gym.make("Labyrinth-v0", maze=m, perturb={"tilt_offset_deg": (0.3, -0.2),
                                                    "actuator_delay_s": (0.0, 0.04)})

Each entry is a fixed value or a ``(low, high)`` range drawn uniformly per episode (domain
randomisation) from a generator that the env seeds from its own seed (:func:`episode_rng`). A
missing entry (or one set to None) keeps the nominal value; ``perturb=None`` (or ``{}``) is the
nominal physics, bitwise as without the argument.

Keys (unit; nominal value):

- ``tilt_offset_deg`` (deg, ``(x, y)``; (0, 0)): a mis-levelled board: the base under the gimbal
  is tilted by this much (the action's sign convention: ``+x`` rolls the ball to ``+x``); the
  tilt the board reports does not include it.
- ``actuator_delay_s`` (s; 0): extra dead time of the tilt command (a fraction of a step is a
  linear blend of the two neighbouring commands).
- ``backlash_deg`` (deg; 0): play between the servo and the plate: after a reversal the command
  must move this much before the plate follows.
- ``tilt_rate_scale`` (factor; 1): scales the actuator's rate limits (the joint speed and the
  lift limit under the ball): below 1, slower motors.
- ``plate_warp_mm`` (mm; 0): a warped plate: gentle round hills of this peak height
  (:class:`WarpField`), real collision shapes of the plate, so a ball rolls off them on a level
  board; ``warp_seed`` (integer; 0) is their layout.
- ``friction_scale`` (factor; 1): scales the ball's lateral, rolling and spinning friction.
- ``restitution_scale`` (factor; 1): scales the ball's restitution (its bounce off the walls),
  capped at 1.
- ``ball_radius_scale``, ``ball_mass_scale`` (factors; 1): the ball's radius (its collision
  shape and inertia) and mass.
- ``obs_delay_steps`` (control steps; 0): the observation (positions, tilts, ``achieved_goal``)
  is this many steps old.
- ``obs_noise_m`` (m; 0): Gaussian noise (standard deviation per axis) on each seen ball position;
  a frame keeps its noise as it ages in the observation's history.

A tilt offset's range is a pair of pairs, ``((x_low, y_low), (x_high, y_high))``; an integer
key's range is drawn over the integers ``low .. high`` inclusive. Bad input (an unknown key, a
negative delay, a NaN scale, a range with ``low > high``) raises a ``ValueError`` naming the key.

Only what the controller sees changes under ``obs_delay_steps`` and ``obs_noise_m``: rewards,
success, falls and the ``info`` dict stay the truth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from maze.numbers import plain

__all__ = ["KEYS", "Perturbation", "PerturbValues", "ObservationChannel", "WarpField",
           "episode_rng"]


@dataclass(frozen=True)
class _Key:
    """How one perturbation key is read: its unit, kind and the smallest value it may take."""

    unit: str
    kind: str  # "float", "int" or "pair"
    minimum: float | None  # None: any sign
    strict: bool = False  # the minimum itself is refused (a scale must be > 0)
    nominal: float | tuple[float, float] = 0.0
    maximum: float | None = None


KEYS: dict[str, _Key] = {
    "tilt_offset_deg": _Key("deg", "pair", None, nominal=(0.0, 0.0), maximum=10.0),
    "actuator_delay_s": _Key("s", "float", 0.0, maximum=1.0),
    "backlash_deg": _Key("deg", "float", 0.0, maximum=5.0),
    "tilt_rate_scale": _Key("1", "float", 0.0, strict=True, nominal=1.0, maximum=10.0),
    "plate_warp_mm": _Key("mm", "float", 0.0, maximum=5.0),
    "warp_seed": _Key("1", "int", 0.0),
    "friction_scale": _Key("1", "float", 0.0, nominal=1.0, maximum=100.0),
    "restitution_scale": _Key("1", "float", 0.0, nominal=1.0, maximum=100.0),
    "ball_radius_scale": _Key("1", "float", 0.0, strict=True, nominal=1.0, maximum=2.0),
    "ball_mass_scale": _Key("1", "float", 0.0, strict=True, nominal=1.0, maximum=100.0),
    "obs_delay_steps": _Key("steps", "int", 0.0, maximum=100.0),
    "obs_noise_m": _Key("m", "float", 0.0, maximum=0.01),
}


@dataclass(frozen=True)
class PerturbValues:
    """One episode's perturbation, every key at a value (SI units inside).

    Attributes:
        tilt_offset: ``(2,)`` tilt of the base, rad (``(x, y)``, the action's sign convention).
        actuator_delay: extra command dead time, s.
        backlash: width of the actuator's dead band on reversal, rad.
        tilt_rate_scale: factor on the actuator's rate limits.
        plate_warp: peak amplitude of the plate's height field, m.
        warp_seed: the height field's shape.
        friction_scale: factor on the ball's friction coefficients.
        restitution_scale: factor on the ball's restitution.
        ball_radius_scale: factor on the ball's radius.
        ball_mass_scale: factor on the ball's mass.
        obs_delay_steps: age of the observation, control steps.
        obs_noise: standard deviation of the observed position's noise per axis, m.
    """

    tilt_offset: tuple[float, float] = (0.0, 0.0)
    actuator_delay: float = 0.0
    backlash: float = 0.0
    tilt_rate_scale: float = 1.0
    plate_warp: float = 0.0
    warp_seed: int = 0
    friction_scale: float = 1.0
    restitution_scale: float = 1.0
    ball_radius_scale: float = 1.0
    ball_mass_scale: float = 1.0
    obs_delay_steps: int = 0
    obs_noise: float = 0.0

    @property
    def actuator(self) -> bool:
        """Whether the command path (delay, play, rate) differs from the nominal."""
        return self.actuator_delay > 0 or self.backlash > 0 or self.tilt_rate_scale != 1.0

    @property
    def ball(self) -> bool:
        """Whether the ball's body differs from the nominal."""
        return (self.friction_scale != 1.0 or self.restitution_scale != 1.0
                or self.ball_radius_scale != 1.0 or self.ball_mass_scale != 1.0)

    @property
    def observation(self) -> bool:
        """Whether what the controller sees differs from the truth."""
        return self.obs_delay_steps > 0 or self.obs_noise > 0

    def as_dict(self) -> dict:
        """The values in the ``perturb`` dict's own keys and units (degrees, mm, ...)."""
        return {
            "tilt_offset_deg": tuple(math.degrees(v) for v in self.tilt_offset),
            "actuator_delay_s": self.actuator_delay,
            "backlash_deg": math.degrees(self.backlash),
            "tilt_rate_scale": self.tilt_rate_scale,
            "plate_warp_mm": self.plate_warp * 1e3,
            "warp_seed": self.warp_seed,
            "friction_scale": self.friction_scale,
            "restitution_scale": self.restitution_scale,
            "ball_radius_scale": self.ball_radius_scale,
            "ball_mass_scale": self.ball_mass_scale,
            "obs_delay_steps": self.obs_delay_steps,
            "obs_noise_m": self.obs_noise,
        }


def _number(key: str, value, what: str = "value") -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        raise ValueError(f"perturb[{key!r}]: the {what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"perturb[{key!r}]: the {what} must be finite, got {plain(value)}")
    return v


def _check_scalar(key: str, spec: _Key, v: float, what: str) -> float:
    unit = "" if spec.unit == "1" else f" {spec.unit}"
    if spec.minimum is not None:
        if v < spec.minimum or (spec.strict and v == spec.minimum):
            op = ">" if spec.strict else ">="
            raise ValueError(f"perturb[{key!r}]: the {what} must be {op} {plain(spec.minimum)}"
                             f"{unit}, got {plain(v)}")
    if spec.maximum is not None and abs(v) > spec.maximum:
        raise ValueError(f"perturb[{key!r}]: the {what} must be at most {plain(spec.maximum)}"
                         f"{unit} in size, got {plain(v)}")
    if spec.kind == "int" and not float(v).is_integer():
        raise ValueError(f"perturb[{key!r}]: the {what} must be a whole number, got {plain(v)}")
    return v


def _is_seq(value) -> bool:
    return isinstance(value, list | tuple | np.ndarray) or (
        hasattr(value, "__len__") and hasattr(value, "__getitem__")
        and not isinstance(value, str | bytes | Mapping))


def _parse_entry(key: str, value) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of one entry, as float arrays (shape ``()`` or ``(2,)``); low == high for
    a fixed value."""
    spec = KEYS[key]
    if spec.kind == "pair":
        if not _is_seq(value) or len(value) != 2:
            raise ValueError(f"perturb[{key!r}] must be (x, y) in degrees or a range "
                             f"((x_low, y_low), (x_high, y_high)), got {value!r}")
        if all(_is_seq(v) for v in value):
            lo, hi = value
            if len(lo) != 2 or len(hi) != 2:
                raise ValueError(f"perturb[{key!r}]: a range is ((x_low, y_low), (x_high, "
                                 f"y_high)), got {value!r}")
            low = np.array([_number(key, v, "low") for v in lo])
            high = np.array([_number(key, v, "high") for v in hi])
        elif not any(_is_seq(v) for v in value):
            low = high = np.array([_number(key, v) for v in value])
        else:
            raise ValueError(f"perturb[{key!r}] must be (x, y) or ((x_low, y_low), (x_high, "
                             f"y_high)), got {value!r}")
        for v in np.concatenate([low, high]):
            _check_scalar(key, spec, float(v), "value")
    else:
        if _is_seq(value):
            if len(value) != 2 or any(_is_seq(v) for v in value):
                raise ValueError(f"perturb[{key!r}] must be a number or a range (low, high), "
                                 f"got {value!r}")
            low = np.array(_check_scalar(key, spec, _number(key, value[0], "low"), "low"))
            high = np.array(_check_scalar(key, spec, _number(key, value[1], "high"), "high"))
        else:
            low = high = np.array(_check_scalar(key, spec, _number(key, value), "value"))
    if np.any(low > high):
        raise ValueError(f"perturb[{key!r}]: a range needs low <= high, got low "
                         f"{plain(low)} > high {plain(high)}")
    return low, high


@dataclass(frozen=True)
class Perturbation:
    """A validated ``perturb`` dict: per key a fixed value or a range (see the module docstring).

    Build it with :meth:`of`; :meth:`sample` draws one episode's :class:`PerturbValues`.

    Attributes:
        entries: ``{key: (low, high)}`` in the dict's own units (degrees, mm, ...); a fixed value
            has ``low == high``.
    """

    entries: dict = field(default_factory=dict)

    @classmethod
    def of(cls, perturb: Mapping | Perturbation | None) -> Perturbation | None:
        """The validated perturbation, or None for the nominal physics (None or ``{}``).

        Raises:
            ValueError: not a dict, an unknown key (the known ones listed), or a bad value
                (named by its key).
        """
        if perturb is None or isinstance(perturb, Perturbation):
            return perturb
        if not isinstance(perturb, Mapping):
            raise ValueError(f"perturb must be a dict of named perturbations or None, got "
                             f"{type(perturb).__name__}")
        unknown = sorted(str(k) for k in perturb if k not in KEYS)
        if unknown:
            raise ValueError(f"unknown perturbation key(s) {', '.join(map(repr, unknown))}; "
                             f"known: {', '.join(KEYS)}")
        entries = {key: _parse_entry(key, perturb[key]) for key in KEYS
                   if perturb.get(key) is not None}
        if not entries:
            return None
        return cls(entries)

    @property
    def randomised(self) -> bool:
        """Whether any entry is a range (drawn per episode)."""
        return any(np.any(lo != hi) for lo, hi in self.entries.values())

    def sample(self, rng: np.random.Generator) -> PerturbValues:
        """One episode's values: ranges drawn uniformly with ``rng`` (in :data:`KEYS` order, one
        draw per ranged entry, none for a fixed one), the rest fixed or nominal."""
        out: dict[str, object] = {}
        for key in KEYS:
            if key not in self.entries:
                continue
            lo, hi = self.entries[key]
            spec = KEYS[key]
            if np.all(lo == hi):
                v = lo.copy()
            elif spec.kind == "int":
                v = np.array(rng.integers(int(lo), int(hi), endpoint=True))
            else:
                v = rng.uniform(lo, hi)
            out[key] = v
        return _values(out)

    def as_dict(self) -> dict:
        """The entries as a plain ``perturb`` dict (ranges as ``(low, high)`` tuples)."""
        out = {}
        for key, (lo, hi) in self.entries.items():
            if np.all(lo == hi):
                out[key] = lo.tolist() if lo.ndim else float(lo)
            else:
                out[key] = (lo.tolist(), hi.tolist()) if lo.ndim else (float(lo), float(hi))
        return out


def _values(raw: dict) -> PerturbValues:
    """:class:`PerturbValues` from drawn entries in the dict's units."""
    kw: dict[str, object] = {}
    if "tilt_offset_deg" in raw:
        kw["tilt_offset"] = tuple(math.radians(float(v)) for v in raw["tilt_offset_deg"])
    conv = {"actuator_delay_s": ("actuator_delay", 1.0),
            "backlash_deg": ("backlash", math.pi / 180.0),
            "tilt_rate_scale": ("tilt_rate_scale", 1.0),
            "plate_warp_mm": ("plate_warp", 1e-3),
            "friction_scale": ("friction_scale", 1.0),
            "restitution_scale": ("restitution_scale", 1.0),
            "ball_radius_scale": ("ball_radius_scale", 1.0),
            "ball_mass_scale": ("ball_mass_scale", 1.0),
            "obs_noise_m": ("obs_noise", 1.0)}
    for key, (name, factor) in conv.items():
        if key in raw:
            kw[name] = float(raw[key]) * factor
    for key, name in (("warp_seed", "warp_seed"), ("obs_delay_steps", "obs_delay_steps")):
        if key in raw:
            kw[name] = int(raw[key])
    return PerturbValues(**kw)


def episode_rng(seed: int | None, env_rng: np.random.Generator) -> np.random.Generator:
    """The generator an episode's perturbation is drawn with.

    With a reset seed, a stream of its own derived from that seed (so the env's own draws, the
    start and the goal, are the same as without the perturbation: perturbed and nominal episodes
    of one seed are paired). Without one, a stream seeded by one draw of the env's generator.
    """
    if seed is not None:
        return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0x5EED,)))
    return np.random.default_rng(int(env_rng.integers(2**63)))


class ObservationChannel:
    """What the controller sees: the ball positions and tilts late and noisy.

    Keeps the last ``history + delay`` frames; each frame's position gets its noise once, when it
    is recorded, so a frame keeps the same error as it moves through the observation's history.
    The ball's velocity (of a velocity goal's ``achieved_goal``) is delayed, not noisy.

    Args:
        history: frames in the observation (:data:`maze.env.HISTORY`).
        delay: age of the newest frame shown, control steps.
        noise: standard deviation of the position noise per axis, m.
        rng: the noise generator.
    """

    def __init__(self, history: int, delay: int, noise: float, rng: np.random.Generator) -> None:
        self.history, self.delay, self.noise = int(history), int(delay), float(noise)
        self.rng = rng
        n = self.history + self.delay
        self._pos = np.zeros((n, 2))
        self._tilt = np.zeros((n, 2))
        self._vel = np.zeros((n, 2))

    def _noisy(self, pos) -> np.ndarray:
        p = np.asarray(pos, dtype=np.float64)
        if self.noise > 0:
            p = p + self.rng.normal(0.0, self.noise, size=2)
        return p

    def reset(self, pos, tilt, vel=(0.0, 0.0)) -> None:
        """Fill the history with the resting state (each frame with its own noise)."""
        for i in range(len(self._pos)):
            self._pos[i] = self._noisy(pos)
        self._tilt[:] = tilt
        self._vel[:] = vel

    def record(self, pos, tilt, vel=(0.0, 0.0)) -> None:
        """Add the newest true frame: position (m), tilt (rad), velocity (m/s), each ``(2,)``."""
        for buf in (self._pos, self._tilt, self._vel):
            buf[:-1] = buf[1:]
        self._pos[-1] = self._noisy(pos)
        self._tilt[-1] = tilt
        self._vel[-1] = vel

    def seen(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(history, 2)`` positions (m) and tilts (rad) as the controller sees them, oldest
        first, and the ball's velocity then, ``(2,)`` m/s."""
        end = len(self._pos) - self.delay
        return (self._pos[end - self.history:end], self._tilt[end - self.history:end],
                self._vel[end - 1])


class WarpField:
    """The relief of a warped plate: gentle round hills of peak height ``amplitude`` metres.

    The plate's surface is the upper envelope of the flat plate and ``K`` spherical caps (the
    tops of very large spheres that rise through the plate): hill ``k`` has its centre uniform
    over the plate, a base radius between a fifth and a half of the plate's shorter side and a
    height between 30 % and 100 % of ``amplitude`` (the first is the tallest, so the peak is
    ``amplitude``), all drawn from ``seed``. ``K`` covers the plate about twice over. Where hills
    overlap, the surface has a shallow valley; at a hill's rim it meets the plate at its rim
    slope ``2 a / rho`` (0.3 mm over 5 cm: 0.7 degrees).

    Spheres are exact, edge-free shapes in Bullet: a ball rolls over them smoothly. A triangle
    mesh or a height field of the same relief is not usable at this scale (measured: a ball rolling
    across a flat 1 cm triangle mesh at 2 degrees drifts 2-4 mm sideways per second and is slowed
    by 3-7 % on its internal edges; box tiles slow it by 4-11 % at their seams).

    Args:
        size: ``(width, height)`` of the plate, m.
        amplitude: peak height, m.
        seed: the relief's shape.
    """

    def __init__(self, size, amplitude: float, seed: int) -> None:
        self.size = (float(size[0]), float(size[1]))
        self.amplitude, self.seed = float(amplitude), int(seed)
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(0x3A4F,)))
        w, h = self.size
        short = min(w, h)
        rho_lo, rho_hi = 0.2 * short, 0.5 * short
        k = int(np.clip(math.ceil(2.0 * w * h / (math.pi * ((rho_lo + rho_hi) / 2) ** 2)), 3, 40))
        centre = rng.uniform(-0.5, 0.5, size=(k, 2)) * np.array([w, h])
        rho = rng.uniform(rho_lo, rho_hi, size=k)
        a = self.amplitude * rng.uniform(0.3, 1.0, size=k)
        a[0] = self.amplitude
        keep = a > 0
        self.centres, self.base_radii, self.heights = centre[keep], rho[keep], a[keep]
        # A cap of height a and base radius rho is the top of a sphere of this radius.
        self.sphere_radii = (self.base_radii**2 + self.heights**2) / (2.0 * self.heights)

    @property
    def spheres(self) -> np.ndarray:
        """``(K, 4)`` the hills' spheres ``(x, y, z, radius)`` in the board frame, m (centres
        below the plate; the plate's top is ``z = 0``)."""
        z = self.heights - self.sphere_radii
        return np.column_stack([self.centres, z, self.sphere_radii])

    def _caps(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = xy[..., None, :] - self.centres  # (..., K, 2)
        r2 = (d**2).sum(axis=-1)
        R = self.sphere_radii
        z = np.sqrt(np.maximum(R**2 - r2, 0.0)) - (R - self.heights)
        return np.where(r2 < self.base_radii**2, z, 0.0), d

    def height(self, xy) -> np.ndarray:
        """Height of the plate's surface above ``z = 0`` at board points ``(..., 2)``, m."""
        xy = np.asarray(xy, dtype=np.float64)
        if len(self.heights) == 0:
            return np.zeros(xy.shape[:-1])
        z, _ = self._caps(xy)
        return np.maximum(z.max(axis=-1), 0.0)

    def gradient(self, xy) -> np.ndarray:
        """``(..., 2)`` slope ``(dh/dx, dh/dy)`` of the surface at board points ``(..., 2)``."""
        xy = np.asarray(xy, dtype=np.float64)
        if len(self.heights) == 0:
            return np.zeros(xy.shape)
        z, d = self._caps(xy)
        k = z.argmax(axis=-1)
        top = np.take_along_axis(z, k[..., None], axis=-1)[..., 0]
        dk = np.take_along_axis(d, k[..., None, None], axis=-2)[..., 0, :]
        zc = (self.sphere_radii - self.heights)[k]
        g = -dk / (top + zc)[..., None]  # d/dx sqrt(R^2 - r^2) = -x / sqrt(R^2 - r^2)
        return np.where((top > 0)[..., None], g, 0.0)
