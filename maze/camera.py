"""Cameras over the board: the straight-down picture, and a camera as a real one sees the board.

Two cameras render the PyBullet scene with the TinyRenderer (no display needed):

- :class:`OverheadCamera`, the picture of the board: straight down at the pivot from 1 m, the
  board with its frame and all its markers framed with a 5 % margin, no noise. It is
  ``board.camera_image`` by default and what ``env.render()`` returns.
- :class:`PerspectiveCamera`, configured by a :class:`CameraConfig`: a pinhole camera above the
  board with a small tilt and offset (not straight down), its own lighting, optional lens
  distortion (OpenCV's model), blur, exposure and seeded image noise, and a frame rate and
  latency (default 60 Hz, one frame late). :meth:`PerspectiveCamera.step`, called after each
  simulation step, exposes a frame when one is due and returns the frames a real camera would
  have delivered by then. ``Board(camera=CameraConfig(...))`` makes it the board's camera.

The board carries eight fiducial markers for the camera (:func:`fiducials`): a colour patch on
each corner of the frame's top and a larger patch of the same colour on the plate's level just
outside each corner. They are visual only (no collision) and lie at two known heights, so one
image fixes the camera's full projection of the board (``maze.vision``).

Pixel convention (OpenCV): pixel ``(u, v)`` has its centre at integer coordinates, ``u`` to the
right, ``v`` down; ``K`` is the usual 3 x 3 camera matrix.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, replace

import numpy as np
import pybullet as p

from maze.geometry import FRAME_THICKNESS
from maze.numbers import plain

MAX_PIXELS = 4096  # per side: beyond this TinyRenderer's buffers fail
WALL_HEIGHT = 0.012  # m: the board's default wall (and frame) height, as maze.board.Board's

# Fiducial markers: one colour per corner, in the order (+x, +y), (-x, +y), (-x, -y), (+x, -y).
# The hues (cyan, blue, violet, magenta) are far from the plate's and walls' browns and the goal
# pad's green, so a marker is told by its hue whatever the lighting.
MARKER_RGB = ((0.0, 0.72, 0.82), (0.12, 0.28, 0.95), (0.5, 0.12, 0.92), (0.88, 0.1, 0.72))
FRAME_MARKER = 0.008  # m: edge of the square patch on each corner of the frame's top
PLATE_MARKER = 0.018  # m: edge of the square patch at the plate's level outside each corner
PLATE_MARKER_GAP = 0.012  # m: between the frame's outer corner and a plate patch, per axis
MARKER_THICKNESS = 2e-4  # m


def check_size(width, height) -> tuple[int, int]:
    """``(width, height)`` as positive ints of at most :data:`MAX_PIXELS`.

    Raises:
        ValueError: naming the bad value (a negative or zero size aborts PyBullet's renderer).
    """
    out = []
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer | float) or (
                isinstance(v, float) and not v.is_integer()):
            raise ValueError(f"image {name} must be a whole number of pixels, got {plain(v)}")
        if not 1 <= int(v) <= MAX_PIXELS:
            raise ValueError(f"image {name} must be in [1, {MAX_PIXELS}] pixels, got {plain(v)}")
        out.append(int(v))
    return out[0], out[1]


def check_image_size(key: str, value) -> tuple[int, int]:
    """An option ``key`` that is a ``(width, height)`` in pixels, checked by :func:`check_size`.

    Raises:
        ValueError: naming ``key`` and the value.
    """
    try:
        size = tuple(value)
    except TypeError:
        raise ValueError(f"{key} must be (width, height) in pixels, got {value!r}") from None
    if len(size) != 2:
        raise ValueError(f"{key} must be (width, height) in pixels, got {value!r}")
    try:
        return check_size(*size)
    except ValueError as exc:
        raise ValueError(f"{key}={plain(size)}: {exc}") from None


# ---------------------------------------------------------------------------- fiducials
@dataclass(frozen=True)
class Fiducials:
    """The board's eight fiducial markers, in the board frame.

    Attributes:
        points: ``(8, 3)`` patch centres, metres: the four frame-top patches (``z`` = wall
            height), then the four plate-level patches (``z = 0``), each in corner order
            ``(+x, +y), (-x, +y), (-x, -y), (+x, -y)``.
        edges: ``(8,)`` patch edge lengths, metres.
        rgb: ``(8, 3)`` patch colours in ``[0, 1]``.
        corner: ``(8,)`` corner index 0-3 of each patch.
        frame_level: ``(8,)`` bool, True for the frame-top patches.
    """

    points: np.ndarray
    edges: np.ndarray
    rgb: np.ndarray
    corner: np.ndarray
    frame_level: np.ndarray

    @property
    def extent(self) -> np.ndarray:
        """``(2,)`` half width and half height of the box around every patch, metres."""
        reach = np.abs(self.points[:, :2]) + self.edges[:, None] / 2
        return reach.max(axis=0)


CORNER_SIGNS = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)


def fiducials(size: tuple[float, float], wall_height: float = WALL_HEIGHT,
              frame_thickness: float = FRAME_THICKNESS) -> Fiducials:
    """Where the markers of a board with playing area ``size`` (metres) sit.

    Args:
        size: ``(width, height)`` of the playing area, metres.
        wall_height: height of the frame's top above the plate, metres.
        frame_thickness: width of the frame around the playing area, metres.
    """
    hw, hh = float(size[0]) / 2, float(size[1]) / 2
    t = float(frame_thickness)
    frame_c = np.array([hw + t / 2, hh + t / 2])
    plate_c = np.array([hw + t + PLATE_MARKER_GAP + PLATE_MARKER / 2,
                        hh + t + PLATE_MARKER_GAP + PLATE_MARKER / 2])
    pts = np.vstack([np.column_stack([CORNER_SIGNS * frame_c, np.full(4, float(wall_height))]),
                     np.column_stack([CORNER_SIGNS * plate_c, np.zeros(4)])])
    return Fiducials(points=pts, edges=np.array([FRAME_MARKER] * 4 + [PLATE_MARKER] * 4),
                     rgb=np.array(MARKER_RGB * 2), corner=np.tile(np.arange(4), 2),
                     frame_level=np.arange(8) < 4)


# ---------------------------------------------------------------------------- straight down
class OverheadCamera:
    """Straight-down view of a board of ``size`` metres, with its frame and its markers.

    The field of view is fitted so that the whole board, its frame's top (closer to the camera
    than the plate) and all eight fiducial markers (:func:`fiducials`) lie inside the picture
    with ``margin`` to spare on the binding axis, whatever the picture's aspect: so a map can be
    read off ``env.render()`` (:func:`vision.map_from_image`).

    Args:
        size: ``(width, height)`` of the playing area, m.
        distance: camera height above the pivot, m.
        margin: share of the half extent of the board with its markers added around it.
        wall_height: height of the frame's top above the plate, m.
    """

    def __init__(self, size: tuple[float, float], distance: float = 1.0,
                 margin: float = 0.05, wall_height: float = WALL_HEIGHT) -> None:
        self.size = (float(size[0]), float(size[1]))
        self.distance = float(distance)
        self.margin = float(margin)
        self.wall_height = float(wall_height)
        self._view = None

    def half_tangents(self) -> tuple[float, float]:
        """``(tan_x, tan_y)``: half-angle tangents that hold the board, frame and markers."""
        markers = fiducials(self.size, self.wall_height)
        reach = np.abs(markers.points[:, :2]) + markers.edges[:, None] / 2
        depth = self.distance - markers.points[:, 2]
        hw, hh = self.size[0] / 2 + FRAME_THICKNESS, self.size[1] / 2 + FRAME_THICKNESS
        top = self.distance - self.wall_height
        tx = max(float((reach[:, 0] / depth).max()), hw / top)
        ty = max(float((reach[:, 1] / depth).max()), hh / top)
        return tx * (1 + self.margin), ty * (1 + self.margin)

    def fov_deg(self, width: int, height: int) -> float:
        """Vertical field of view of a ``width`` x ``height`` picture, degrees."""
        tx, ty = self.half_tangents()
        return 2 * math.degrees(math.atan(max(ty, tx * height / width)))

    def image(self, client, width: int | None = 128, height: int | None = 128) -> np.ndarray:
        """``(height, width, 3)`` uint8 RGB picture rendered by ``client``."""
        width, height = check_size(128 if width is None else width,
                                   128 if height is None else height)
        if self._view is None:
            self._view = client.computeViewMatrix([0, 0, self.distance], [0, 0, 0], [0, 1, 0])
        projection = client.computeProjectionMatrixFOV(self.fov_deg(width, height),
                                                       width / height, 0.1, 2 * self.distance)
        img = client.getCameraImage(width, height, self._view, projection,
                                    renderer=p.ER_TINY_RENDERER,
                                    flags=p.ER_NO_SEGMENTATION_MASK)[2]
        return np.asarray(img, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


# ---------------------------------------------------------------------------- the real camera
def _number(name: str, value, low: float | None = None, high: float | None = None,
            open_low: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ValueError(f"camera {name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (low is not None and (v < low or (open_low and v == low))) or (
            high is not None and v > high):
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        br = "(" if open_low else "["
        raise ValueError(f"camera {name} must be in {br}{lo}, {hi}], got {value!r}")
    return v


def _vector(name: str, value, n: int | tuple[int, ...]) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"camera {name} must be numbers, got {value!r}") from None
    sizes = (n,) if isinstance(n, int) else n
    if arr.shape[0] not in sizes or not np.isfinite(arr).all():
        raise ValueError(f"camera {name} must be {' or '.join(map(str, sizes))} finite numbers, "
                         f"got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class CameraConfig:
    """A camera above the board: where it is, its lens and sensor, its light and its timing.

    The camera looks at ``aim`` (a point of the board at rest) from ``distance`` metres, its
    optical axis ``tilt_deg`` from the vertical, the camera displaced towards ``azimuth_deg``
    (measured in the board plane from ``+x``, counter-clockwise), the image turned ``roll_deg``
    about the optical axis. Image up is the board's ``+y`` for a small tilt and roll.

    Attributes:
        width: image width, pixels.
        height: image height, pixels.
        fov_deg: vertical field of view, degrees.
        tilt_deg: angle between the optical axis and the vertical, degrees.
        azimuth_deg: direction of the camera from the aim point, degrees (-90: from the ``-y``
            side).
        roll_deg: rotation of the image about the optical axis, degrees.
        aim: ``(x, y)`` board point at the image centre, metres (an offset from the board's
            centre).
        distance: camera distance from ``aim``, metres; None to place it so that the board and
            its markers span ``fill`` of the image.
        fill: share of the image's width or height (whichever binds) the board with its markers
            spans when ``distance`` is None.
        light_direction: ``(3,)`` direction towards the light, world frame.
        ambient: ambient light coefficient (TinyRenderer).
        diffuse: diffuse light coefficient.
        specular: specular light coefficient.
        shadow: render shadows.
        distortion: OpenCV distortion coefficients ``(k1, k2, p1, p2[, k3])`` of the lens, or
            None for an ideal pinhole.
        noise: standard deviation of the sensor's Gaussian read noise, grey levels (0-255).
        shot_noise: photon noise: a pixel of level ``L`` gets an extra standard deviation of
            ``sqrt(shot_noise * L)`` grey levels.
        exposure: brightness gain applied before the sensor clips at 255 (above 1 over-exposes).
        blur: standard deviation of a Gaussian defocus blur, pixels (0: sharp).
        supersample: render at this many times the resolution per axis and average down (an
            image sensor integrates light over each pixel; 1: one ray per pixel).
        fps: frames per second (at most the simulation's step rate: one frame per step).
        latency: seconds from a frame's exposure until it is delivered; None for one frame
            period (``1 / fps``).
        seed: seed of the image noise; None for a fresh one.
    """

    width: int = 640
    height: int = 480
    fov_deg: float = 40.0
    tilt_deg: float = 6.0
    azimuth_deg: float = -100.0
    roll_deg: float = 1.0
    aim: tuple[float, float] = (0.004, -0.003)
    distance: float | None = None
    fill: float = 0.92
    light_direction: tuple[float, float, float] = (0.35, -0.25, 1.0)
    ambient: float = 0.6
    diffuse: float = 0.4
    specular: float = 0.03
    shadow: bool = False
    distortion: tuple[float, ...] | None = None
    noise: float = 2.0
    shot_noise: float = 0.0
    exposure: float = 1.0
    blur: float = 0.0
    supersample: int = 1
    fps: float = 60.0
    latency: float | None = None
    seed: int | None = 0

    def __post_init__(self) -> None:
        check_size(self.width, self.height)
        s = self.supersample
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or not 1 <= s <= 8:
            raise ValueError(f"camera supersample must be an int in [1, 8], got {s!r}")
        check_size(self.width * s, self.height * s)
        _number("fov_deg", self.fov_deg, 1.0, 150.0)
        _number("tilt_deg", self.tilt_deg, 0.0, 60.0)
        _number("azimuth_deg", self.azimuth_deg)
        _number("roll_deg", self.roll_deg)
        object.__setattr__(self, "aim", _vector("aim", self.aim, 2))
        if self.distance is not None:
            _number("distance", self.distance, 0.0, 100.0, open_low=True)
        _number("fill", self.fill, 0.05, 1.0)
        light = _vector("light_direction", self.light_direction, 3)
        if not any(light):
            raise ValueError("camera light_direction must not be the zero vector")
        object.__setattr__(self, "light_direction", light)
        for name in ("ambient", "diffuse", "specular", "noise", "shot_noise", "blur"):
            _number(name, getattr(self, name), 0.0)
        _number("exposure", self.exposure, 0.0, open_low=True)
        _number("fps", self.fps, 0.0, 10000.0, open_low=True)
        if self.latency is not None:
            _number("latency", self.latency, 0.0, 10.0)
        if self.distortion is not None:
            object.__setattr__(self, "distortion",
                               _vector("distortion", self.distortion, (4, 5)))
        if self.seed is not None and (isinstance(self.seed, bool)
                                      or not isinstance(self.seed, int | np.integer)):
            raise ValueError(f"camera seed must be an int or None, got {self.seed!r}")
        if not isinstance(self.shadow, bool | np.bool_):
            raise ValueError(f"camera shadow must be True or False, got {self.shadow!r}")

    @classmethod
    def of(cls, spec: CameraConfig | dict | None) -> CameraConfig | None:
        """A config from a config, a plain dict of its fields (a Hydra node), or None.

        Raises:
            ValueError: an unknown field (the known ones listed) or a bad value.
        """
        if spec is None or isinstance(spec, CameraConfig):
            return spec
        if not isinstance(spec, dict):
            raise ValueError(f"camera must be a CameraConfig, a dict of its fields or None, got "
                             f"{type(spec).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(spec) - known)
        if unknown:
            raise ValueError(f"unknown camera field(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(known))}")
        return cls(**spec)

    @property
    def period(self) -> float:
        """Time between exposures, s."""
        return 1.0 / self.fps

    @property
    def delay(self) -> float:
        """Time from exposure to delivery, s."""
        return self.period if self.latency is None else float(self.latency)

    def with_(self, **changes) -> CameraConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class Frame:
    """One delivered camera frame.

    Attributes:
        image: ``(H, W, 3)`` uint8 RGB.
        index: frame number since the camera's last :meth:`PerspectiveCamera.reset`.
        exposure_time: simulated time the scene was rendered at, s.
        delivery_time: simulated time the frame reached its reader, s.
    """

    image: np.ndarray = field(repr=False)
    index: int
    exposure_time: float
    delivery_time: float


def look_at_rotation(eye: np.ndarray, target: np.ndarray, roll: float) -> np.ndarray:
    """World-to-camera rotation ``(3, 3)`` (OpenCV axes: x right, y down, z forward).

    Image up follows the world's ``+y`` (for a camera looking roughly down), then the image
    is turned by ``roll`` radians about the optical axis.
    """
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    down = np.array([0.0, -1.0, 0.0])
    y = down - z * z.dot(down)
    if np.linalg.norm(y) < 1e-9:  # looking along y: use -z as down instead
        y = np.array([0.0, 0.0, -1.0]) - z * z[2] * -1.0
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    c, s = math.cos(roll), math.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    return np.vstack([x, y, z])


class PerspectiveCamera:
    """A camera as a real one sees the board: perspective, lit, noisy, late.

    It renders the board's real PyBullet scene (so the plate's tilt is in the picture), averages
    ``supersample`` x ``supersample`` rays per pixel, distorts the picture with OpenCV's lens
    model (``cv2.initInverseRectificationMap`` applied with ``cv2.remap``), blurs it,
    scales it by the exposure, adds seeded read and shot noise and clips it to 8 bits.

    Args:
        size: ``(width, height)`` of the board's playing area, metres (frames the view).
        config: the camera's settings.
        wall_height: height of the board's frame, metres (frames the view).
        rng: the noise generator; None for ``np.random.default_rng(config.seed)``.

    Attributes:
        K: ``(3, 3)`` camera matrix, pixels.
        dist: ``(5,)`` OpenCV distortion coefficients (zeros without distortion).
        R: ``(3, 3)`` world-to-camera rotation; ``t``: ``(3,)`` translation
            (``x_cam = R x + t``); ``position``: ``(3,)`` camera centre, metres.
    """

    def __init__(self, size: tuple[float, float], config: CameraConfig | None = None,
                 wall_height: float = WALL_HEIGHT, rng: np.random.Generator | None = None
                 ) -> None:
        self.size = (float(size[0]), float(size[1]))
        self.config = CameraConfig() if config is None else CameraConfig.of(config)
        self.wall_height = float(wall_height)
        cfg = self.config
        self.rng = rng if rng is not None else np.random.default_rng(cfg.seed)
        self.markers = fiducials(self.size, self.wall_height)
        w, h = cfg.width, cfg.height
        f = (h / 2) / math.tan(math.radians(cfg.fov_deg) / 2)
        self.K = np.array([[f, 0, w / 2 - 0.5], [0, f, h / 2 - 0.5], [0, 0, 1.0]])
        d = np.zeros(5)
        if cfg.distortion is not None:
            d[: len(cfg.distortion)] = cfg.distortion
        self.dist = d
        self._aim = np.array([cfg.aim[0], cfg.aim[1], 0.0])
        tilt, az = math.radians(cfg.tilt_deg), math.radians(cfg.azimuth_deg)
        self._direction = np.array([math.sin(tilt) * math.cos(az),
                                    math.sin(tilt) * math.sin(az), math.cos(tilt)])
        self.R = look_at_rotation(self._aim + self._direction, self._aim,
                                  math.radians(cfg.roll_deg))
        distance = cfg.distance if cfg.distance is not None else self._fit_distance()
        self.distance = float(distance)
        self.position = self._aim + self.distance * self._direction
        self.t = -self.R @ self.position
        self._maps = None
        self._pending: deque[Frame] = deque()
        self.reset()

    # ------------------------------------------------------------------ geometry
    def _outline(self) -> np.ndarray:
        """``(N, 3)`` points the view must hold: the markers' corners and the frame's."""
        m = self.markers
        pts = []
        for c, e in zip(m.points, m.edges, strict=True):
            for sx, sy in CORNER_SIGNS:
                pts.append(c + [sx * e / 2, sy * e / 2, 0.0])
        hw, hh = self.size[0] / 2 + FRAME_THICKNESS, self.size[1] / 2 + FRAME_THICKNESS
        for sx, sy in CORNER_SIGNS:
            pts.append([sx * hw, sy * hh, self.wall_height])
        return np.asarray(pts)

    def _fit_distance(self) -> float:
        """The distance at which the outline spans ``fill`` of the image (bisection)."""
        pts = self._outline()
        cfg = self.config
        half = np.array([cfg.width / 2, cfg.height / 2])
        lo, hi = 0.02, 50.0
        for _ in range(60):
            mid = math.sqrt(lo * hi)
            cam = (pts - (self._aim + mid * self._direction)) @ self.R.T
            if (cam[:, 2] <= 0).any():
                lo = mid
                continue
            uv = self.K[0, 0] * cam[:, :2] / cam[:, 2:3]
            span = np.max(np.abs(uv) / half)
            lo, hi = (mid, hi) if span > cfg.fill else (lo, mid)
        return hi

    @property
    def projection(self) -> np.ndarray:
        """``(3, 4)`` the pinhole projection ``K [R | t]`` of world points (no distortion)."""
        return self.K @ np.column_stack([self.R, self.t])

    def project(self, points) -> np.ndarray:
        """Pixel positions ``(N, 2)`` of world points ``(N, 3)`` (metres), lens included."""
        import cv2

        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        rvec = cv2.Rodrigues(self.R)[0]
        uv = cv2.projectPoints(pts, rvec, self.t, self.K, self.dist)[0]
        return uv.reshape(-1, 2)

    def calibration(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K, dist)``: what a calibration of this camera (a checkerboard) would give."""
        return self.K.copy(), self.dist.copy()

    def _gl_matrices(self, scale: int) -> tuple[list[float], list[float], int, int]:
        """PyBullet's view and projection matrices (column-major) and the render size."""
        cfg = self.config
        w, h = cfg.width * scale, cfg.height * scale
        flip = np.diag([1.0, -1.0, -1.0])  # OpenCV camera axes -> OpenGL's (y up, z back)
        view = np.eye(4)
        view[:3, :3] = flip @ self.R
        view[:3, 3] = flip @ self.t
        near, far = 0.02 * self.distance, 4.0 * self.distance + 1.0
        f = 1.0 / math.tan(math.radians(cfg.fov_deg) / 2)
        # The TinyRenderer puts pixel centres half a pixel right of and above OpenCV's
        # convention (measured on marker centroids); the (0, 2) and (1, 2) terms shift the
        # picture back by half a pixel, so that K describes it exactly.
        proj = np.array([[f * h / w, 0, 1.0 / w, 0], [0, f, 1.0 / h, 0],
                         [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                         [0, 0, -1, 0]])
        return view.T.reshape(-1).tolist(), proj.T.reshape(-1).tolist(), w, h

    # ------------------------------------------------------------------ pictures
    def image(self, client, width: int | None = None, height: int | None = None) -> np.ndarray:
        """One frame of the scene in ``client`` now: ``(H, W, 3)`` uint8 RGB.

        Args:
            client: a ``BulletClient`` (the board's).
            width: image width, pixels; None for the config's (another size keeps the field of
                view and scales the camera matrix).
            height: image height, pixels; None for the config's.
        """
        cfg = self.config
        if (width is not None and width != cfg.width) or (height is not None
                                                          and height != cfg.height):
            w, h = check_size(cfg.width if width is None else width,
                              cfg.height if height is None else height)
            other = PerspectiveCamera(self.size, cfg.with_(width=w, height=h,
                                                            distance=self.distance),
                                      self.wall_height, self.rng)
            return other.image(client)
        s = cfg.supersample
        view, proj, w, h = self._gl_matrices(s)
        img = client.getCameraImage(
            w, h, view, proj, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
            lightDirection=list(cfg.light_direction), lightAmbientCoeff=cfg.ambient,
            lightDiffuseCoeff=cfg.diffuse, lightSpecularCoeff=cfg.specular,
            shadow=int(cfg.shadow))[2]
        rgb = np.asarray(img, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]
        return self.sensor(rgb)

    def sensor(self, rgb: np.ndarray) -> np.ndarray:
        """What the lens and sensor make of a rendered picture ``(H s, W s, 3)`` uint8: area
        averaging, distortion, blur, exposure, noise, 8-bit clipping."""
        import cv2

        cfg = self.config
        img = rgb.astype(np.float32)
        if cfg.supersample > 1:
            img = cv2.resize(img, (cfg.width, cfg.height), interpolation=cv2.INTER_AREA)
        if cfg.distortion is not None and any(cfg.distortion):
            mx, my = self._distortion_maps()
            img = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if cfg.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), cfg.blur)
        if cfg.exposure != 1.0:
            img *= cfg.exposure
        np.clip(img, 0.0, 255.0, out=img)
        if cfg.noise > 0 or cfg.shot_noise > 0:
            sigma = cfg.noise if cfg.shot_noise == 0 else np.sqrt(
                cfg.noise**2 + cfg.shot_noise * img)
            img += self.rng.standard_normal(img.shape, dtype=np.float32) * sigma
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def _distortion_maps(self) -> tuple[np.ndarray, np.ndarray]:
        """For each output (distorted) pixel, where it lies in the ideal pinhole picture."""
        import cv2

        if self._maps is None:
            size = (self.config.width, self.config.height)
            self._maps = cv2.initInverseRectificationMap(self.K, self.dist, np.eye(3), self.K,
                                                         size, cv2.CV_32FC1)
        return self._maps

    # ------------------------------------------------------------------ timing
    def reset(self, t: float = 0.0) -> None:
        """Start the frame clock at time ``t`` (s): the first exposure is due then; frames in
        flight are dropped."""
        self._next = float(t)
        self._pending.clear()
        self._count = 0

    def step(self, t: float, board) -> list[Frame]:
        """Advance the camera to simulated time ``t`` (s), after a simulation step.

        Exposes a frame if one is due (rendering ``board`` as it is now: exposures fall on the
        first simulation step at or after each nominal time ``k / fps``, and each frame carries
        the time it was really exposed), then returns the frames delivered by ``t`` (exposure
        plus latency), oldest first.

        Args:
            t: simulated time now, s.
            board: a :class:`maze.board.Board` (rendered through ``board.camera_image``).
        """
        eps = 1e-9
        if t + eps >= self._next:
            img = board.camera_image(camera=self)
            self._pending.append(Frame(img, self._count, float(t), float(t) + self.config.delay))
            self._count += 1
            period = self.config.period
            self._next += period * max(1, math.floor((t + eps - self._next) / period) + 1)
        out = []
        while self._pending and self._pending[0].delivery_time <= t + eps:
            out.append(self._pending.popleft())
        return out
