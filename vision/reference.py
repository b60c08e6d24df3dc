"""Finding the board in an image: its fiducial markers and the camera's projection of it.

The board carries eight colour patches (:func:`maze.camera.fiducials`): one on each corner of
the frame's top and one at the plate's level outside each corner, the two of a corner in the
same colour. Patches are found by hue and saturation (the hues are far from the board's browns),
told apart by colour (the corner) and size (the plate's patch is four times larger). Eight
points at two known heights fix the camera's full 3 x 4 projection of the board frame by the
direct linear transform (Hartley and Zisserman, *Multiple View Geometry*, 2nd ed., section 7.1,
with normalised coordinates): no camera calibration is needed, the board's tilt is in it, and
the projection of any height follows (the wall tops at the frame's height, the holes on the
plate, the ball's centre at its radius).

With the frame's four patches only (the straight-down :class:`maze.camera.OverheadCamera` does
not see the plate's patches) a homography of the frame's top is all an image gives; every height
is then mapped as if it were the frame's (a warning is logged).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np

from maze.camera import MARKER_RGB, WALL_HEIGHT, Fiducials, fiducials
from maze.geometry import FRAME_THICKNESS, LayoutError

logger = logging.getLogger(__name__)

CORNER_NAMES = ("(+x, +y)", "(-x, +y)", "(-x, -y)", "(+x, -y)")
MIN_SATURATION = 100  # OpenCV units (0-255): the patches are at 220-255, the board below 180
MIN_VALUE = 50  # OpenCV units: darker pixels have no reliable hue
HUE_TOLERANCE = 9  # OpenCV hue units (2 degrees each): the corner hues are 20 apart
MIN_AREA = 3  # pixels of the smallest patch accepted
MAX_RMS = 1.0  # px: markers that fit no single camera worse than this are refused


class BoardNotFound(LayoutError):
    """An image in which the board, or enough of it, cannot be seen."""


def marker_hues() -> np.ndarray:
    """``(4,)`` OpenCV hue (0-180) of each corner's colour."""
    rgb = np.clip(np.rint(np.asarray(MARKER_RGB) * 255), 0, 255).astype(np.uint8)[None]
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[0, :, 0].astype(float)


HUES = marker_hues()


def check_image(image) -> np.ndarray:
    """An ``(H, W, 3)`` uint8 RGB image, or a ValueError saying what it is instead."""
    if not isinstance(image, np.ndarray):
        raise ValueError(f"image must be an (H, W, 3) uint8 RGB array, got "
                         f"{type(image).__name__}")
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be an (H, W, 3) uint8 RGB array, got shape "
                         f"{image.shape} and dtype {image.dtype}")
    if min(image.shape[:2]) < 16:
        raise ValueError(f"image of {image.shape[1]} x {image.shape[0]} pixels is too small")
    return image


def marker_mask(hsv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels that may be a marker (bool ``(H, W)``) and their nearest corner (int, -1 none)."""
    h = hsv[..., 0].astype(np.int16)
    d = np.abs(h[..., None] - HUES.astype(np.int16))
    corner = np.argmin(d, axis=-1)
    ok = (d.min(axis=-1) <= HUE_TOLERANCE) & (hsv[..., 1] >= MIN_SATURATION) & (
        hsv[..., 2] >= MIN_VALUE)
    return ok, np.where(ok, corner, -1)


def find_markers(image: np.ndarray, hsv: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The eight patches in a whole image.

    Args:
        image: ``(H, W, 3)`` uint8 RGB.
        hsv: the image in OpenCV's HSV, if already converted.

    Returns:
        ``(8, 2)`` pixel centroids (NaN where a patch was not found) in the order of
        :func:`maze.camera.fiducials`, and ``(8,)`` their areas in pixels (0 where missing).
        A patch touching the image's edge counts as not found (its centroid would be biased).
    """
    if hsv is None:
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    ok, corner = marker_mask(hsv)
    n, labels, stats, cents = cv2.connectedComponentsWithStats(ok.astype(np.uint8), 4)
    uv = np.full((8, 2), np.nan)
    area = np.zeros(8)
    hgt, wid = ok.shape
    per_corner: list[list[tuple[int, int]]] = [[] for _ in range(4)]
    for i in range(1, n):
        x, y, w, h, a = stats[i]
        if a < MIN_AREA:
            continue
        cs = corner[y:y + h, x:x + w][labels[y:y + h, x:x + w] == i]
        c = int(np.bincount(cs, minlength=4).argmax())
        touches = x == 0 or y == 0 or x + w == wid or y + h == hgt
        per_corner[c].append((int(a), i if not touches else -i))
    for c, blobs in enumerate(per_corner):
        blobs.sort(reverse=True)
        if len(blobs) >= 2 and blobs[0][0] >= 1.5 * blobs[1][0]:
            pairs = ((4 + c, blobs[0]), (c, blobs[1]))  # the plate's patch is the larger
        elif len(blobs) == 1:  # one patch only: on the frame if the frame surrounds it
            i = abs(blobs[0][1])
            pairs = (((c if _on_frame(hsv, stats[i]) else 4 + c), blobs[0]),)
        else:
            continue  # two of one size: which is which is unknown
        for slot, (a, i) in pairs:
            if i > 0:
                uv[slot] = soft_centroid(image, labels, stats[i], i)
                area[slot] = a
    return uv, area


def soft_centroid(image: np.ndarray, labels: np.ndarray, stat: np.ndarray, index: int,
                  offset=(0, 0)) -> np.ndarray:
    """The centroid of blob ``index`` weighted by each pixel's coverage (sub-pixel).

    A pixel on the patch's edge shows a mix of the patch's colour (the median inside the
    blob) and what surrounds it there (the colour of the nearest pixels of a ring outside);
    its weight is its position between the two. Pixels of other blobs are left out.

    Args:
        image: ``(H, W, 3)`` uint8 RGB (the window ``labels`` was computed on).
        labels: ``(H, W)`` int component labels.
        stat: ``(5,)`` the blob's ``x, y, w, h, area``.
        index: the blob's label.
        offset: ``(x, y)`` of the window in the whole image, pixels.

    Returns:
        ``(2,)`` centroid ``(u, v)`` in the whole image's pixels.
    """
    x, y, w, h = (int(v) for v in stat[:4])
    g = 2
    hgt, wid = labels.shape
    x0, y0, x1, y1 = max(x - g, 0), max(y - g, 0), min(x + w + g, wid), min(y + h + g, hgt)
    lab = labels[y0:y1, x0:x1]
    blob = (lab == index).astype(np.uint8)
    near = cv2.dilate(blob, np.ones((3, 3), np.uint8)) > 0
    ring = (cv2.dilate(blob, np.ones((5, 5), np.uint8)) > 0) & ~near
    core = cv2.erode(blob, np.ones((3, 3), np.uint8)) > 0
    px = image[y0:y1, x0:x1].astype(np.float32)
    ring &= lab == 0
    if ring.sum() < 3:
        ring = ~near
    inside = np.median(px[core if core.sum() >= 1 else blob.astype(bool)], axis=0)
    # What a pixel on the edge mixes with is its nearest ring pixel's colour (the ring need
    # not be uniform: a frame patch has the frame on one side and what lies outside on another).
    known = ring.astype(np.float32)
    outside = px * known[..., None]
    for _ in range(4):
        total_c, count = cv2.blur(outside, (3, 3)), cv2.blur(known, (3, 3))
        fill = (known == 0) & (count > 0)
        outside[fill] = total_c[fill] / count[fill][:, None]
        known[fill] = 1.0
    outside = np.where(known[..., None] > 0, outside, inside * 0)
    d = inside - outside
    dd = np.maximum((d * d).sum(axis=2), 1e-6)
    wgt = np.clip(((px - outside) * d).sum(axis=2) / dd, 0.0, 1.0)
    # A pixel that is no such mix (a third colour) counts by the blob's outline alone.
    off = ((px - outside - wgt[..., None] * d) ** 2).sum(axis=2) > 0.04 * dd
    wgt = np.where(off, blob.astype(np.float32), wgt)
    wgt = np.where(near & ((lab == 0) | (lab == index)), wgt, 0.0)
    total = wgt.sum()
    yy, xx = np.mgrid[y0:y1, x0:x1]
    return np.array([(wgt * xx).sum() / total + offset[0], (wgt * yy).sum() / total + offset[1]])


def _on_frame(hsv: np.ndarray, stat: np.ndarray) -> bool:
    """Whether the ring of pixels around a blob (``x, y, w, h, area``) is mostly the board's
    brown (a patch on the frame) rather than what lies outside the board."""
    x, y, w, h = (int(v) for v in stat[:4])
    g = max(2, (w + h) // 4)
    hgt, wid = hsv.shape[:2]
    win = hsv[max(y - g, 0):min(y + h + g, hgt), max(x - g, 0):min(x + w + g, wid)]
    ring = np.ones(win.shape[:2], bool)
    ring[min(g, y):min(g, y) + h, min(g, x):min(g, x) + w] = False
    px = win[ring]
    brown = (px[:, 0] <= 30) & (px[:, 1] >= 60) & (px[:, 2] >= 30)
    return bool(brown.mean() > 0.5) if len(px) else False


def refine_markers(image: np.ndarray, guess: np.ndarray, radius: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The patches near where they were: a small window around each guess (for tracking).

    Args:
        image: ``(H, W, 3)`` uint8 RGB.
        guess: ``(8, 2)`` expected pixel centroids.
        radius: ``(8,)`` half window per patch, pixels.

    Returns:
        As :func:`find_markers`; NaN where the window holds no patch of the corner's colour.
    """
    hgt, wid = image.shape[:2]
    uv = np.full((8, 2), np.nan)
    area = np.zeros(8)
    for k in range(8):
        gx, gy = guess[k]
        r = int(np.ceil(radius[k]))
        x0, y0 = max(int(gx) - r, 0), max(int(gy) - r, 0)
        x1, y1 = min(int(gx) + r + 2, wid), min(int(gy) + r + 2, hgt)
        if x1 - x0 < 3 or y1 - y0 < 3:
            continue
        hsv = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_RGB2HSV)
        ok, corner = marker_mask(hsv)
        ok &= corner == k % 4
        n, labels, stats, cents = cv2.connectedComponentsWithStats(ok.astype(np.uint8), 4)
        best, best_d = 0, np.inf
        for i in range(1, n):
            if stats[i, 4] < MIN_AREA:
                continue
            d = np.hypot(cents[i, 0] + x0 - gx, cents[i, 1] + y0 - gy)
            if d < best_d:
                best, best_d = i, d
        if best == 0:
            continue
        x, y, w, h = stats[best, :4]
        if (x == 0 and x0 > 0) or (y == 0 and y0 > 0) or (x + w == x1 - x0 and x1 < wid) or (
                y + h == y1 - y0 and y1 < hgt):
            continue  # cut by the window: the guess was too far off
        if x + x0 == 0 or y + y0 == 0 or x + x0 + w == wid or y + y0 + h == hgt:
            continue  # cut by the image's edge
        uv[k] = soft_centroid(image[y0:y1, x0:x1], labels, stats[best], best, (x0, y0))
        area[k] = stats[best, 4]
    return uv, area


def dlt(points: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """The ``(3, 4)`` projection of 3-D points ``(N, 3)`` onto pixels ``(N, 2)``, N >= 6, by
    the normalised direct linear transform (points must not be coplanar)."""
    X = np.asarray(points, float)
    x = np.asarray(uv, float)
    mx, sx = X.mean(axis=0), X.std(axis=0)
    sx = np.where(sx > 1e-12, sx, 1.0)
    mu, su = x.mean(axis=0), x.std() + 1e-12
    T3 = np.diag([*(1 / sx), 1.0])
    T3[:3, 3] = -mx / sx
    T2 = np.diag([1 / su, 1 / su, 1.0])
    T2[:2, 2] = -mu / su
    Xn = (X - mx) / sx
    xn = (x - mu) / su
    n = len(X)
    Xh = np.column_stack([Xn, np.ones(n)])
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = Xh
    A[0::2, 8:12] = -xn[:, :1] * Xh
    A[1::2, 4:8] = Xh
    A[1::2, 8:12] = -xn[:, 1:2] * Xh
    Pn = np.linalg.svd(A)[2][-1].reshape(3, 4)
    P = np.linalg.inv(T2) @ Pn @ T3
    if (P @ np.append(X.mean(axis=0), 1.0))[2] < 0:
        P = -P
    return P / np.linalg.norm(P[2, :3])


@dataclass(frozen=True)
class BoardView:
    """Where the board is in one image: the camera's projection of the board frame.

    Attributes:
        P: ``(3, 4)`` projection of board-frame points ``(x, y, z, 1)`` (metres; ``z`` up from
            the plate's top) to homogeneous pixels of the (undistorted) image.
        markers: ``(8, 2)`` marker centroids found, pixels.
        rms: root-mean-square reprojection error of the markers, pixels.
        full: True when both heights were seen (the projection of every height is exact);
            False for the frame's patches only (every height mapped as the frame's).
        shape: ``(H, W)`` of the image.
    """

    P: np.ndarray
    markers: np.ndarray
    rms: float
    full: bool
    shape: tuple[int, int]

    def homography(self, z: float) -> np.ndarray:
        """``(3, 3)`` map of the board plane at height ``z`` (m): ``(x, y, 1)`` -> pixels."""
        P = self.P
        return np.column_stack([P[:, 0], P[:, 1], P[:, 3] + z * P[:, 2]])

    def project(self, points) -> np.ndarray:
        """Pixels ``(N, 2)`` of board-frame points ``(N, 3)`` in metres."""
        X = np.asarray(points, float).reshape(-1, 3)
        h = X @ self.P[:, :3].T + self.P[:, 3]
        return h[:, :2] / h[:, 2:3]

    def to_board(self, uv, z: float) -> np.ndarray:
        """Board ``(x, y)`` ``(N, 2)`` of pixels ``(N, 2)`` seen on the plane at height ``z``."""
        H = np.linalg.inv(self.homography(z))
        q = np.column_stack([np.asarray(uv, float).reshape(-1, 2), np.ones(len(np.atleast_2d(
            uv)))]) @ H.T
        return q[:, :2] / q[:, 2:3]

    def scale(self, xy, z: float) -> np.ndarray:
        """Pixels per metre at board points ``(N, 2)`` on the plane at height ``z`` (the mean of
        the two axes' scales)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        d = 1e-3
        pts = np.column_stack([xy, np.full(len(xy), z)])
        c = self.project(pts)
        ex = self.project(pts + [d, 0, 0]) - c
        ey = self.project(pts + [0, d, 0]) - c
        return (np.linalg.norm(ex, axis=1) + np.linalg.norm(ey, axis=1)) / (2 * d)


def _view(markers: Fiducials, uv: np.ndarray, shape: tuple[int, int]) -> BoardView | None:
    """The view from the found markers, or None when too few were found."""
    found = ~np.isnan(uv[:, 0])
    if found.all():
        P = dlt(markers.points, uv)
        full = True
    elif found[markers.frame_level].all():
        idx = np.flatnonzero(markers.frame_level)
        H = cv2.getPerspectiveTransform(markers.points[idx, :2].astype(np.float32),
                                        uv[idx].astype(np.float32))
        P = np.column_stack([H[:, 0], H[:, 1], np.zeros(3), H[:, 2]])
        full = False
    else:
        return None
    pts = markers.points[found]
    h = pts @ P[:, :3].T + P[:, 3]
    res = h[:, :2] / h[:, 2:3] - uv[found]
    rms = float(np.sqrt((res**2).sum(axis=1).mean()))
    return BoardView(P, uv.copy(), rms, full, shape)


def locate_board(image: np.ndarray, size: tuple[float, float], wall_height: float = WALL_HEIGHT,
                 frame_thickness: float = FRAME_THICKNESS, max_rms: float = MAX_RMS
                 ) -> BoardView:
    """Find the board in an (undistorted) image.

    Args:
        image: ``(H, W, 3)`` uint8 RGB.
        size: ``(width, height)`` of the playing area, metres.
        wall_height: height of the frame's top above the plate, metres.
        frame_thickness: width of the board's frame, metres.
        max_rms: largest reprojection error of the markers accepted, pixels.

    Raises:
        BoardNotFound: no marker seen (no board in the image), the board cut off at the image's
            edge, markers missing, or markers that fit no single camera (a lens distortion not
            corrected, a marker covered), each said in the message.
    """
    image = check_image(image)
    markers = fiducials(size, wall_height, frame_thickness)
    uv, _ = find_markers(image)
    found = ~np.isnan(uv[:, 0])
    names = [f"{CORNER_NAMES[c]} {'frame' if f else 'plate'} marker"
             for c, f in zip(markers.corner, markers.frame_level, strict=True)]
    if not found.any():
        clipped = float((image.max(axis=2) >= 254).mean())
        hint = (f" (the frame looks over-exposed: {clipped:.0%} of its pixels are at the "
                "sensor's ceiling)" if clipped > 0.5 else "")
        raise BoardNotFound("no board in the image: none of its 8 fiducial markers (colour "
                            f"patches on the frame's corners and outside them) was found{hint}")
    view = _view(markers, uv, image.shape[:2])
    if view is None or not view.full:
        missing = [names[i] for i in np.flatnonzero(~found)]
        if view is None:
            why = ("the board is cut off at the image's edge"
                   if _missing_outside(markers, uv, image.shape[:2]) else
                   "markers are hidden or washed out (covered, blurred or over-exposed)")
            raise BoardNotFound(f"{why}: {int(found.sum())} of its 8 fiducial markers found, "
                                f"missing: {', '.join(missing)}")
        logger.warning("only the frame's markers were found (missing: %s): every height is "
                       "mapped as the frame's top, so plate features are off by the parallax",
                       ", ".join(missing))
    if view.rms > max_rms:
        raise BoardNotFound(
            f"the 8 fiducial markers fit no single camera (reprojection error "
            f"{view.rms:.2f} px > {max_rms:g} px): an uncorrected lens distortion (pass "
            f"calibration=(K, dist)), a covered marker or a wrong size/wall height "
            f"({size[0]:g} x {size[1]:g} m, walls {wall_height:g} m)")
    hw, hh = size[0] / 2 + frame_thickness, size[1] / 2 + frame_thickness
    outline = view.project([[sx * hw, sy * hh, wall_height] for sx, sy in
                            ((1, 1), (-1, 1), (-1, -1), (1, -1))])
    hgt, wid = image.shape[:2]
    if (outline < 0).any() or (outline[:, 0] > wid - 1).any() or (outline[:, 1] > hgt - 1).any():
        raise BoardNotFound("the board is cut off at the image's edge: its frame's corners "
                            f"project to {np.round(outline, 1).tolist()} in a {wid} x {hgt} "
                            "image")
    return view


def _missing_outside(markers: Fiducials, uv: np.ndarray, shape: tuple[int, int]) -> bool:
    """Whether a missing marker would lie outside the image, judged by a homography of the
    found ones (their heights ignored), or, with fewer than four found, whether a found one
    lies near the image's edge."""
    found = ~np.isnan(uv[:, 0])
    h, w = shape
    if found.sum() >= 4:
        H, _ = cv2.findHomography(markers.points[found, :2], uv[found])
        if H is not None:
            q = np.column_stack([markers.points[~found, :2], np.ones((~found).sum())]) @ H.T
            p = q[:, :2] / q[:, 2:3]
            return bool(((p[:, 0] < 0) | (p[:, 1] < 0) | (p[:, 0] > w - 1)
                         | (p[:, 1] > h - 1)).any())
    m = 0.08 * min(h, w)
    p = uv[found]
    return bool(((p[:, 0] < m) | (p[:, 1] < m) | (p[:, 0] > w - 1 - m)
                 | (p[:, 1] > h - 1 - m)).any())
