"""One camera frame -> a metric maze: walls as rectangles, holes as discs (or squares).

:func:`map_from_image` finds the board by its fiducial markers (:mod:`vision.reference`),
classifies every pixel, rectifies the classes onto the board's planes and reads the geometry off
the rectified masks:

1. **Colours.** The plate, the wall tops and the holes' black are measured in the image (robust
   medians of pixels of the right hue and saturation). A pixel of one surface is labelled by
   its colour (:func:`classify`): plate, a wall's top, a wall's side (the wall's colour in more
   or less light), hole, or other (the ball, the goal pad, the markers: unknown for the map). A
   pixel on an edge takes the label of the nearest pure pixel, and its coverage is its colour's
   place between the plate's and that surface's local colour: exact for a pixel straddling one
   edge, since a sensor averages light over its area.
2. **Two planes.** A wall is a box 12 mm high seen in perspective: its top, on the frame's
   plane, and its sides facing the camera. Rectified on the frame's plane (homography of the
   tops) the wall's picture is its footprint grown towards the camera's nadir by its sides;
   rectified on the plate's plane it is the footprint grown away from the nadir by its top. The
   footprint is exactly the part both agree on (the minimum of the two soft masks). Holes lie on
   the plate and are read on the plate's plane; plate hidden behind a wall is unknown there.
3. **Walls** are the footprint's rectangles (:mod:`vision.rectangles`): edge lines at
   sub-pixel positions, a non-uniform grid, few rectangles.
4. **Holes** are the dark regions off the walls: round ones become discs (centre and radius from
   the soft area, or a least-squares circle fit to the visible rim where a wall hides part of
   it), square ones (a grid layout's hole cells) become square holes on the walls' grid lines.
5. The **start** is where the ball is (if it is on the board and fits), the **goal** the green
   goal pad (if any).

Bad input fails with a :class:`~vision.reference.BoardNotFound` (a
:class:`~maze.geometry.LayoutError`) saying what was not found: no board, a board cut off at
the edge, markers that fit no camera, a frame whose edges are not where its markers put them
(an uncorrected lens, a wrong size), an over-exposed, under-exposed or blurred frame, colours
that tell no walls from plate.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import shapely

from maze.camera import WALL_HEIGHT, fiducials
from maze.geometry import FRAME_THICKNESS, STEEL_BALL_RADIUS, Raster
from maze.layout import LayoutError, Maze
from maze.numbers import plain
from vision.rectangles import rectangles
from vision.reference import BoardNotFound, BoardView, check_image, locate_board

logger = logging.getLogger(__name__)

DEFAULT_RESOLUTION = 2.5e-4  # m: pixel of the rectified masks
# m: the pixels a map can be read at: a wall (4 mm or more) must span at least 4 of them
RESOLUTION_RANGE = (5e-5, 1e-3)
MIN_HOLE_RADIUS = 0.0015  # m: darker blobs smaller than a disc of this radius are noise
MAX_CLIPPED = 0.03  # share of the board's pixels allowed at the sensor's ceiling
MAX_EDGE_WIDTH = 1.2  # px: widest 25-75 % edge of the markers accepted (sharp: 0.5)
HOLE_WALL_SLACK = 5e-4  # m: a hole found overlapping a wall by less is shrunk to touch it
MAX_FRAME_OFFSET = 1.0  # px: largest distance of the frame's edge from where the markers put it
MAX_GRID_CELLS = 1e5  # grid-view cells of a seen maze (planners raster 100 pixels per cell)
SIDE_CONTRAST = 0.15  # a wall pixel this much darker or brighter than the tops is a side


@dataclass
class SeenBoard:
    """Everything :func:`see_board` read off one image.

    Attributes:
        maze: the metric maze seen.
        view: where the board is in the (undistorted) image.
        raster: the rectified masks' pixel grid over the playing area.
        footprint: ``raster.shape`` float, wall coverage (0-1) of each rectified pixel.
        dark: ``raster.shape`` float, hole coverage (0-1) on the plate's plane.
        unknown: ``raster.shape`` bool, pixels hidden behind walls or by the ball or the goal.
        rectified: ``raster.shape + (3,)`` uint8, the image rectified on the plate's plane.
        colours: the measured ``plate``, ``wall`` and ``hole`` colours (RGB, 0-255).
        ball: ``(2,)`` the ball's board position seen, metres, or None.
        goal: ``(2,)`` the goal pad's centre seen, metres, or None.
        notes: measurements of the image (marker fit, exposure, sharpness), for reports.
    """

    maze: Maze
    view: BoardView
    raster: Raster
    footprint: np.ndarray
    dark: np.ndarray
    unknown: np.ndarray
    rectified: np.ndarray
    colours: dict
    ball: np.ndarray | None = None
    goal: np.ndarray | None = None
    notes: dict = field(default_factory=dict)


def map_from_image(image: np.ndarray, size: tuple[float, float], *,
                   wall_height: float = WALL_HEIGHT, calibration=None,
                   resolution: float = DEFAULT_RESOLUTION,
                   ball_radius: float = STEEL_BALL_RADIUS, name: str = "seen") -> Maze:
    """The metric maze in one overhead camera frame.

    Args:
        image: ``(H, W, 3)`` uint8 RGB frame (``env.render()``; a file read by OpenCV is BGR:
            reverse its last axis first).
        size: ``(width, height)`` of the playing area, metres.
        wall_height: height of the walls and the frame above the plate, metres.
        calibration: ``(K, dist)`` of a camera with lens distortion (OpenCV's ``(3, 3)`` camera
            matrix and distortion coefficients): the frame is undistorted first. None for an
            undistorted frame.
        resolution: pixel of the rectified masks, metres.
        ball_radius: radius of the ball the start must fit, metres.
        name: the maze's name.

    Returns:
        A metric :class:`~maze.layout.Maze` (``Maze.from_geometry``): walls ``(K, 4)``
        rectangles, holes ``(N, 3)`` discs, square holes as ``pits``, the ball's position as
        start and the goal pad as goal where seen.

    Raises:
        BoardNotFound: the board cannot be seen well enough (the message says why).
        ValueError: a bad argument.
    """
    return see_board(image, size, wall_height=wall_height, calibration=calibration,
                     resolution=resolution, ball_radius=ball_radius, name=name).maze


def map_from_file(path, size: tuple[float, float], **kwargs) -> Maze:
    """:func:`map_from_image` of an image file (PNG, JPEG: anything OpenCV reads).

    Raises:
        LayoutError: the file cannot be read as an image, or the board cannot be seen in it.
    """
    from pathlib import Path

    p = Path(path)
    image = cv2.imread(str(p), cv2.IMREAD_COLOR) if p.is_file() else None
    if image is None:
        raise LayoutError(f"{p}: not an image file that OpenCV can read")
    kwargs.setdefault("name", p.stem)
    try:
        return map_from_image(np.ascontiguousarray(image[:, :, ::-1]), size, **kwargs)
    except BoardNotFound as exc:
        raise BoardNotFound(f"{p}: {exc}") from None


def see_board(image: np.ndarray, size: tuple[float, float], *, wall_height: float = WALL_HEIGHT,
              frame_thickness: float = FRAME_THICKNESS, calibration=None,
              resolution: float = DEFAULT_RESOLUTION, ball_radius: float = STEEL_BALL_RADIUS,
              name: str = "seen") -> SeenBoard:
    """:func:`map_from_image` with everything it read (masks, view, colours) kept."""
    image = check_image(image)
    size = _check_size(size)
    for what, v in (("wall_height", wall_height), ("resolution", resolution),
                    ("ball_radius", ball_radius), ("frame_thickness", frame_thickness)):
        if isinstance(v, bool) or not isinstance(v, int | float | np.number) or not (
                math.isfinite(v) and v > 0):
            raise ValueError(f"{what} must be a positive number of metres, got {plain(v)}")
    lo, hi = RESOLUTION_RANGE
    if not lo <= resolution <= hi:
        raise ValueError(
            f"resolution={float(resolution):.4g} m is outside {lo:g} to {hi:g} m: "
            + ("coarser than the walls allow (a wall a few millimetres thick spans fewer than "
               "the 4 pixels a wall needs, and the map would come out without walls)"
               if resolution > hi else "so fine the rectified masks would not fit in memory"))
    if calibration is not None:
        K, dist = (np.asarray(c, float) for c in calibration)
        image = cv2.undistort(image, K, dist)
    view = locate_board(image, size, wall_height, frame_thickness)
    region = _board_region(view, size, wall_height, frame_thickness, image.shape[:2])
    notes = {"marker_rms_px": view.rms, "full_view": view.full}
    _check_exposure(image, region, notes)
    _check_sharpness(image, view, fiducials(size, wall_height, frame_thickness), notes)
    colours = _reference_colours(image, region)
    _check_frame(image, colours["wall"], view, size, wall_height, frame_thickness, notes)
    classes = classify(image, colours)
    wall_soft = classes.coverage * ((classes.label == TOP) | (classes.label == SIDE))
    # A wall's top on the frame's plane; a pixel of side next to a top may hold part of the top
    # (its edge facing the camera), so it counts too: the plate's plane fixes that edge.
    tops = classes.label == TOP
    near_top = cv2.dilate(tops.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    top_soft = classes.coverage * (tops | ((classes.label == SIDE) & near_top))
    dark_soft = classes.coverage * (classes.label == HOLE)
    # The goal pad lies flat on the plate: where it is seen, no wall is (it is plate for the
    # walls). The ball stands above the walls' tops and may hide them: unknown.
    # A hole beside the goal may lie partly under the pad: for the holes the pad is unknown.
    goal_px = (classes.label == OTHER) & _goal_mask(image)
    other = ((classes.label == OTHER) & ~goal_px).astype(np.float32)

    raster = Raster.over(size, resolution)
    A = np.array([[resolution, 0, raster.x0 + resolution / 2],
                  [0, -resolution, raster.y0 - resolution / 2], [0, 0, 1.0]])
    shape = (raster.shape[1], raster.shape[0])

    def warp(img: np.ndarray, z: float, border: float = 0.0) -> np.ndarray:
        return cv2.warpPerspective(img, view.homography(z) @ A, shape,
                                   flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                   borderMode=cv2.BORDER_CONSTANT, borderValue=border)

    w_top, w_plate = warp(top_soft, wall_height), warp(wall_soft, 0.0)
    footprint = np.minimum(w_top, w_plate)
    unknown_top, unknown_plate = warp(other, wall_height) > 0.1, warp(other, 0.0) > 0.1
    fb = footprint > 0.5
    silhouette = w_plate > 0.5
    hidden = cv2.dilate((silhouette & ~fb).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    hidden |= unknown_plate
    dark = warp(dark_soft, 0.0)
    rectified = cv2.warpPerspective(image, view.homography(0.0) @ A, shape,
                                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)

    px = resolution
    # Where the frame's inner sides are seen on the frame's plane, a wall touching the frame
    # has no edge to see there (its top runs into the frame's side): unknown for the walls.
    # The same holds where a wall meets another: the walls are read twice, the second time
    # without the sides the first reading puts there.
    frame_bands, across = _frame_sides(view, raster, size, wall_height)
    blind = frame_bands | unknown_top | unknown_plate
    runs = {"min_run": max(4, int(round(1.5e-3 / px))), "min_size": max(2.0, 1e-3 / px)}
    wall_rects, _ = rectangles(fb, footprint, ~blind, **runs)
    sides, side_across = _wall_sides(view, raster, wall_rects, wall_height, A)
    across = np.where(across > 0, across, side_across)
    blind |= sides
    wall_rects, (xs, ys) = rectangles(fb, footprint, ~blind, across=across, **runs)
    hidden_holes = hidden | (warp(goal_px.astype(np.float32), 0.0) > 0.1)
    discs, pit_mask = _holes(dark, fb | silhouette, hidden_holes, px)
    pit_rects = np.zeros((0, 4))
    if pit_mask.any():
        pit_rects, _ = rectangles(pit_mask, np.where(pit_mask, 1.0, dark), ~hidden_holes,
                                  min_run=max(4, int(round(1e-3 / px))),
                                  min_size=max(2.0, 1e-3 / px), guides=(xs, ys))
    walls = _to_metres(wall_rects, raster)
    pits = _to_metres(pit_rects, raster)
    holes = np.array([[raster.x0 + cx * px, raster.y0 - cy * px, r * px] for cx, cy, r in discs]
                     ).reshape(-1, 3)
    ball = _find_ball(image, view, region, ball_radius)
    goal = _find_goal(image, view, region)
    maze = _build(size, walls, holes, pits, ball, goal, ball_radius, name)
    notes.update(walls=len(walls), holes=len(holes), pits=len(pits))
    return SeenBoard(maze, view, raster, footprint, dark, unknown_top | unknown_plate | hidden,
                     rectified, colours, ball, goal, notes)


SIDE_MARGIN = 3  # px: next to its own wall a side's band keeps that wall's edge
NORMALS = ((1, 0), (-1, 0), (0, 1), (0, -1))  # a face's outward normal, by across code - 1


def _camera_centre(view: BoardView) -> np.ndarray:
    """``(3,)`` the camera's centre in the board frame, metres (the projection's null space)."""
    P = view.P
    return -np.linalg.solve(P[:, :3], P[:, 3])


def _sides_seen(view: BoardView, raster: Raster, faces, wall_height: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """The vertical faces the camera sees (each given by its foot, ``((xa, ya), (xb, yb))``
    metres, and its outward normal, one of :data:`NORMALS`; from the plate to ``wall_height``)
    as the image shows them on the plane of the walls' tops: a band beside the face's top
    edge, as wide as its parallax, on the camera's side. A face turned away from the camera
    is not in the image (it lies under its own wall's top).

    Returns:
        ``raster.shape`` bool, the bands, and ``raster.shape`` int8, the across code of each
        band's pixels for :func:`vision.rectangles.rectangles` (1 + the index of the face's
        normal in :data:`NORMALS`: what a band hides continues from beyond it, away from
        the face).
    """
    out = np.zeros(raster.shape, np.uint8)
    code = np.zeros(raster.shape, np.int8)
    res = raster.res
    eye = _camera_centre(view)
    for (xa, ya), (xb, yb), normal in faces:
        nx, ny = normal
        if (eye[0] - (xa + xb) / 2) * nx + (eye[1] - (ya + yb) / 2) * ny <= 0:
            continue
        quad = np.array([[xa, ya, 0.0], [xb, yb, 0.0], [xb, yb, wall_height],
                         [xa, ya, wall_height]])
        xy = view.to_board(view.project(quad), wall_height)
        # Raster pixel j spans [j, j + 1]; OpenCV puts pixel j's centre at j.
        pts = np.column_stack([(xy[:, 0] - raster.x0) / res, (raster.y0 - xy[:, 1]) / res]) - 0.5
        band = np.zeros(raster.shape, np.uint8)
        cv2.fillConvexPoly(band, np.rint(pts * 16).astype(np.int32), 1, cv2.LINE_8, 4)
        out |= band
        code[band > 0] = NORMALS.index(tuple(normal)) + 1
    return out.astype(bool), code


def _frame_sides(view: BoardView, raster: Raster, size, wall_height: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The frame's inner sides on the tops' plane (:func:`_sides_seen`)."""
    hw, hh = size[0] / 2, size[1] / 2
    return _sides_seen(view, raster, (((-hw, -hh), (-hw, hh), (1, 0)),
                                      ((hw, -hh), (hw, hh), (-1, 0)),
                                      ((-hw, -hh), (hw, -hh), (0, 1)),
                                      ((-hw, hh), (hw, hh), (0, -1))), wall_height)


def _wall_sides(view: BoardView, raster: Raster, rects: np.ndarray, wall_height: float,
                A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sides of walls ``rects`` (raster units ``(c0, r0, c1, r1)``) on the tops' plane
    (:func:`_sides_seen`), each without the :data:`SIDE_MARGIN` next to its own wall except
    where another wall's top leans into it, and without the walls' tops farther out.

    Where a wall meets another (a T-junction), the other's top edge runs into this one's side
    and cannot be seen there: the tops' plane shows this wall's side, the plate's plane the
    other's top leaning away from the camera. Next to its own wall a band must stay known (that
    wall's own edge is measured there), except in the spots the walls' tops lean into on the
    plate's plane (the tops carried from their plane to the plate's by the two homographies).

    Args:
        rects: walls of a first reading.
        A: ``(3, 3)`` raster pixel -> board metres.
    """
    res = raster.res
    m = SIDE_MARGIN
    walls = np.zeros(raster.shape, np.uint8)
    for c0, r0, c1, r1 in np.asarray(rects, float).reshape(-1, 4):
        walls[int(round(r0)):int(round(r1)), int(round(c0)):int(round(c1))] = 1
    # A plate-plane raster pixel -> the image pixel it samples -> the tops' plane raster pixel.
    M = np.linalg.inv(view.homography(wall_height) @ A) @ (view.homography(0.0) @ A)
    leaning = cv2.warpPerspective(walls, M, (raster.shape[1], raster.shape[0]),
                                  flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP) > 0
    out = np.zeros(raster.shape, bool)
    code = np.zeros(raster.shape, np.int8)
    union = shapely.union_all(shapely.box(*_to_metres(rects, raster).T)) if len(rects) else None
    for c0, r0, c1, r1 in np.asarray(rects, float).reshape(-1, 4):
        x0, x1 = raster.x0 + c0 * res, raster.x0 + c1 * res
        y0, y1 = raster.y0 - r1 * res, raster.y0 - r0 * res
        faces = _exposed((((x1, y0), (x1, y1), (1, 0)), ((x0, y0), (x0, y1), (-1, 0)),
                          ((x0, y1), (x1, y1), (0, 1)), ((x0, y0), (x1, y0), (0, -1))), union)
        band, bcode = _sides_seen(view, raster, faces, wall_height)
        i0, i1 = max(int(np.floor(r0)) - m, 0), int(np.ceil(r1)) + m
        j0, j1 = max(int(np.floor(c0)) - m, 0), int(np.ceil(c1)) + m
        # Next to its own wall only where another wall's top leans in (not its own: a band
        # rasterised a hair into the wall must not hide the wall's own edge).
        near = leaning[i0:i1, j0:j1].copy()
        a0, a1 = max(int(round(r0)) - 1, 0), int(round(r1)) + 1
        b0, b1 = max(int(round(c0)) - 1, 0), int(round(c1)) + 1
        near[a0 - i0:a1 - i0, b0 - j0:b1 - j0] = False
        band[i0:i1, j0:j1] &= near
        # Farther out, a wall's top is always seen: a nub standing in the band is no side.
        far = walls > 0
        far[i0:i1, j0:j1] = False
        band &= ~far
        code[band & (code == 0)] = bcode[band & (code == 0)]
        out |= band
    return out, np.where(out, code, 0).astype(np.int8)


def _exposed(faces, union, eps: float = 1e-7) -> list:
    """The parts of faces (``((xa, ya), (xb, yb), normal)``, metres) not covered by another
    wall of ``union`` (a wall built against a face hides that part of it)."""
    out = []
    for a, b, n in faces:
        off = eps * np.asarray(n, float)
        line = shapely.LineString([np.add(a, off), np.add(b, off)])
        rest = line.difference(union) if union is not None else line
        for part in shapely.get_parts(rest):
            if isinstance(part, shapely.LineString) and part.length > eps:
                (pa, pb) = np.asarray(part.coords)[[0, -1]] - off
                out.append((tuple(pa), tuple(pb), n))
    return out


# ---------------------------------------------------------------------------- checks
def _check_size(size) -> tuple[float, float]:
    try:
        s = np.asarray(size, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height) in metres, got {size!r}") from None
    if s.shape != (2,) or not np.isfinite(s).all() or (s <= 0).any():
        raise ValueError(f"size must be two positive numbers of metres, got {plain(size)}")
    return float(s[0]), float(s[1])


def _board_region(view: BoardView, size, wall_height: float, frame: float,
                  shape: tuple[int, int]) -> np.ndarray:
    """``(H, W)`` bool: the board's frame and playing area in the image."""
    hw, hh = size[0] / 2 + frame, size[1] / 2 + frame
    outline = view.project([[sx * hw, sy * hh, wall_height] for sx, sy in
                            ((1, 1), (-1, 1), (-1, -1), (1, -1))])
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(outline).astype(np.int32), 1)
    return mask.astype(bool)


def _check_exposure(image: np.ndarray, region: np.ndarray, notes: dict) -> None:
    px = image[region]
    clipped = float((px.max(axis=1) >= 254).mean())
    level = float(np.median(px.max(axis=1)))
    notes.update(clipped=clipped, median_level=level)
    if clipped > MAX_CLIPPED:
        raise BoardNotFound(f"the frame is over-exposed: {clipped:.0%} of the board's pixels are "
                            f"at the sensor's ceiling (at most {MAX_CLIPPED:.0%} allowed), so "
                            "walls, plate and holes cannot be told apart")
    if level < 40:
        raise BoardNotFound(f"the frame is under-exposed: the board's median level is "
                            f"{level:.0f} of 255")


def _check_sharpness(image: np.ndarray, view: BoardView, markers, notes: dict) -> None:
    """Refuse a blurred frame: the edges of the plate's markers must rise from their
    surroundings to their colour within :data:`MAX_EDGE_WIDTH` pixels (25 to 75 %)."""
    sat = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)[..., 1].astype(float)
    widths = []
    for k in np.flatnonzero(~markers.frame_level):
        u, v = view.markers[k]
        if not np.isfinite(u):
            continue
        side = float(markers.edges[k] * view.scale(markers.points[k:k + 1, :2],
                                                    markers.points[k, 2])[0])
        r = int(math.ceil(0.5 * side + 4))
        win = sat[max(int(v) - r, 0):int(v) + r + 1, max(int(u) - r, 0):int(u) + r + 1]
        lo, hi = np.percentile(win, 2), np.percentile(win, 98)
        if hi - lo < 60 or side < 6:
            continue
        a25 = (win > lo + 0.25 * (hi - lo)).sum()
        a75 = (win > lo + 0.75 * (hi - lo)).sum()
        widths.append((a25 - a75) / (4 * math.sqrt(max((a25 + a75) / 2, 1.0))))
    if not widths:
        return
    width = float(np.median(widths))
    notes["edge_width_px"] = width
    if width > MAX_EDGE_WIDTH:
        raise BoardNotFound(f"the frame is blurred: the markers' edges rise over {width:.1f} px "
                            f"(at most {MAX_EDGE_WIDTH:g} px for a map)")


def _check_frame(image: np.ndarray, wall: np.ndarray, view: BoardView, size,
                 wall_height: float, frame: float, notes: dict) -> None:
    """Refuse a frame in which the board's frame is not where the markers put it: its outer
    edges, traced across their middle 70 %, must lie on the predicted straight lines (a lens
    distortion left uncorrected bends them; a wrong size or wall height moves them).

    Across each edge the image's distance from the wall-top colour ``wall`` rises from the
    frame's top to what lies beyond; the edge is where it crosses half way (sub-pixel, from
    bilinear samples).
    """
    hw, hh = size[0] / 2 + frame, size[1] / 2 + frame
    sides = (((-hw, hh), (hw, hh), (0, 1)), ((-hw, -hh), (hw, -hh), (0, -1)),
             ((-hw, -hh), (-hw, hh), (-1, 0)), ((hw, -hh), (hw, hh), (1, 0)))
    steps = np.linspace(-0.8 * frame, 0.8 * frame, 161)  # across the edge (in -> out), m
    dist = np.linalg.norm(image.astype(np.float32) - wall.astype(np.float32), axis=2)
    h, w = dist.shape
    per_px = float(np.median(view.scale(np.zeros((1, 2)), wall_height)))
    worst = 0.0
    for a, b, n in sides:
        a, b, n = np.asarray(a, float), np.asarray(b, float), np.asarray(n, float)
        along = np.linspace(0.15, 0.85, 15)
        pts = (a + along[:, None, None] * (b - a)) + steps[None, :, None] * n
        uv = view.project(np.column_stack([pts.reshape(-1, 2), np.full(pts.size // 2,
                                                                       wall_height)]))
        if (uv < 0).any() or (uv[:, 0] > w - 1).any() or (uv[:, 1] > h - 1).any():
            continue
        uv = uv.reshape(len(along), len(steps), 2).astype(np.float32)
        prof = cv2.remap(dist, uv[..., 0], uv[..., 1], cv2.INTER_LINEAR)
        inside = np.median(prof[:, : len(steps) // 3], axis=1)
        outside = np.median(prof[:, -len(steps) // 4:], axis=1)
        ok = outside - inside > 40  # the frame stands out against what lies beyond
        found = []
        for row, lo, hi in zip(prof[ok], inside[ok], outside[ok], strict=True):
            half = (lo + hi) / 2
            k = np.flatnonzero((row[:-1] < half) & (row[1:] >= half))
            if len(k):
                k = int(k[0])
                frac = (half - row[k]) / (row[k + 1] - row[k])
                found.append(steps[k] + frac * (steps[1] - steps[0]))
        if len(found) >= 5:
            worst = max(worst, float(np.abs(np.asarray(found)).max()) * per_px)
    notes["frame_offset_px"] = worst
    if worst > MAX_FRAME_OFFSET:
        raise BoardNotFound(
            f"the board's frame is {worst:.1f} px off the straight edges its markers predict "
            f"(at most {MAX_FRAME_OFFSET:g} px): a lens distortion not corrected (pass "
            f"calibration=(K, dist)) or a wrong size ({size[0]:g} x {size[1]:g} m) or wall "
            f"height ({wall_height:g} m)")


# ---------------------------------------------------------------------------- colours
def _reference_colours(image: np.ndarray, region: np.ndarray) -> dict:
    """Plate, wall-top and hole colours measured in the board's region (RGB, 0-255)."""
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)[region].astype(float)
    rgb = image[region].astype(float)
    h, s, v = hsv[:, 0], hsv[:, 1], hsv[:, 2]
    brown = (h >= 5) & (h <= 30)
    plate = brown & (s >= 50) & (s < 138) & (v >= 90)
    wall = brown & (s >= 138) & (v >= 40)
    if plate.sum() < 50 or wall.sum() < 50:
        raise BoardNotFound(
            f"cannot tell walls from plate: {int(plate.sum())} plate-coloured and "
            f"{int(wall.sum())} wall-coloured pixels on the board (need 50 of each)")
    wall_v = v[wall]
    tops = wall & (v >= np.percentile(wall_v, 75))
    dark = v < 45
    colours = {"plate": np.median(rgb[plate], axis=0), "wall": np.median(rgb[tops], axis=0)}
    colours["hole"] = (np.median(rgb[dark], axis=0) if dark.sum() >= 30
                       else colours["plate"] * 0.06)
    return colours


PLATE, TOP, SIDE, HOLE, OTHER, MIXED = 0, 1, 2, 3, 4, 5


@dataclass(frozen=True)
class Classes:
    """Per pixel: what it shows and how much of it.

    Attributes:
        label: ``(H, W)`` int8: :data:`PLATE`, :data:`TOP` (a wall's top), :data:`SIDE` (a
            wall's side), :data:`HOLE`, :data:`OTHER` (ball, goal pad, markers, background).
        coverage: ``(H, W)`` float32 share of the pixel that is not plate (0-1): exact for a
            pixel that straddles one edge between the plate and its label's surface.
    """

    label: np.ndarray
    coverage: np.ndarray


def classify(image: np.ndarray, colours: dict, side_contrast: float = SIDE_CONTRAST) -> Classes:
    """Label every pixel and measure its coverage.

    Pixels of one surface (pure) are labelled by colour: plate near the plate's colour; holes
    dark; walls brown and saturated, tops at the tops' brightness and sides darker or brighter
    by more than ``side_contrast``; anything else of another hue or grey and bright is other.
    A pixel between two surfaces (an edge) takes the label of the nearest pure pixel within two
    pixels, and its coverage is its colour's position on the line from the plate's colour to
    the local colour of that surface (the mean of its pure pixels nearby): a sensor averages
    light over the pixel, so that is the share the surface covers.
    """
    img = image.astype(np.float32)
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    h, sat, val = hsv[..., 0], hsv[..., 1].astype(np.float32), hsv[..., 2].astype(np.float32)
    plate = colours["plate"].astype(np.float32)
    wall = colours["wall"].astype(np.float32)
    span = float(np.linalg.norm(wall - plate))
    brown = (h >= 4) & (h <= 32)
    label = np.full(image.shape[:2], MIXED, np.int8)
    near_plate = np.linalg.norm(img - plate, axis=2) < 0.12 * span
    dark_level = 0.5 * (float(colours["hole"].max()) + 0.55 * float(wall.max()))
    is_hole = val < dark_level
    wall_s = float(cv2.cvtColor(wall.astype(np.uint8)[None, None], cv2.COLOR_RGB2HSV)[0, 0, 1])
    plate_s = float(cv2.cvtColor(plate.astype(np.uint8)[None, None], cv2.COLOR_RGB2HSV)[0, 0, 1])
    is_wall = brown & (sat >= plate_s + 0.6 * (wall_s - plate_s)) & ~is_hole
    bright = val / max(float(wall.max()), 1.0)
    is_top = is_wall & (np.abs(bright - 1.0) <= side_contrast)
    other = ~brown & (sat >= 60) & ~is_hole  # goal pad, markers
    other |= (sat < 0.5 * plate_s) & (val > dark_level) & ~is_hole  # ball, background
    label[near_plate] = PLATE
    label[is_wall & ~is_top] = SIDE
    label[is_top] = TOP
    label[is_hole] = HOLE
    label[other & ~near_plate] = OTHER
    # Edge pixels take the nearest pure surface's label (two rings).
    kernel = np.ones((3, 3), np.uint8)
    surf = np.where((label >= TOP) & (label <= HOLE), label, 0).astype(np.uint8)
    for _ in range(2):
        grown = cv2.dilate(surf, kernel)
        fill = (label == MIXED) & (surf == 0) & (grown > 0)
        surf = np.where(fill, grown, surf)
    mixed = label == MIXED
    label = np.where(mixed, np.where(surf > 0, surf, PLATE), label).astype(np.int8)
    # Coverage against the local colour of the pixel's surface.
    cover = np.zeros(image.shape[:2], np.float32)
    for cls in (TOP, SIDE, HOLE):
        pure = ((label == cls) & ~mixed).astype(np.float32)
        cnt = cv2.boxFilter(pure, -1, (7, 7), normalize=False)
        local = cv2.boxFilter(img * pure[..., None], -1, (7, 7), normalize=False)
        ref = {TOP: wall, SIDE: wall * 0.7, HOLE: colours["hole"].astype(np.float32)}[cls]
        local = np.where(cnt[..., None] > 0, local / np.maximum(cnt, 1)[..., None], ref)
        d = local - plate
        n = ((img - plate) * d).sum(axis=2) / np.maximum((d * d).sum(axis=2), 1.0)
        sel = label == cls
        cover[sel] = np.where(mixed[sel], np.clip(n[sel], 0.0, 1.0), 1.0)
    return Classes(label, cover)


# ---------------------------------------------------------------------------- holes
def _holes(dark: np.ndarray, walls: np.ndarray, hidden: np.ndarray, px: float
           ) -> tuple[list[tuple[float, float, float]], np.ndarray]:
    """Round holes ``(cx, cy, r)`` in raster units and the mask of square ones."""
    binary = (dark > 0.5) & ~walls & ~hidden
    n, labels, stats, _ = cv2.connectedComponentsWithStats(binary.astype(np.uint8), 8)
    min_area = math.pi * (MIN_HOLE_RADIUS / px) ** 2
    discs = []
    pits = np.zeros(binary.shape, bool)
    rows, cols = binary.shape
    blocked = cv2.dilate((hidden | walls).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        if area < min_area:
            continue
        g = 3
        x0, y0, x1, y1 = max(x - g, 0), max(y - g, 0), min(x + w + g, cols), min(y + h + g, rows)
        comp = labels[y0:y1, x0:x1] == i
        contour = cv2.findContours(comp.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)[0]
        pts = max(contour, key=len).reshape(-1, 2).astype(float)
        free = ~blocked[y0:y1, x0:x1][pts[:, 1].astype(int), pts[:, 0].astype(int)]
        edge = (pts[:, 0] + x0 <= 0) | (pts[:, 1] + y0 <= 0) | (pts[:, 0] + x0 >= cols - 1) | (
            pts[:, 1] + y0 >= rows - 1)
        free &= ~edge
        occluded = not free.all()
        fit = _fit_circle(pts[free] + 0.5) if free.sum() >= 12 else None
        round_ = fit is not None and fit[3] < 0.06 * fit[2] and _arc_span(pts[free], fit) > 1.5
        if not round_:
            pits[labels == i] = True
            continue
        if not occluded:
            # The soft area and centroid: sub-pixel, from every pixel's coverage.
            near = cv2.dilate(comp.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
            near &= (labels[y0:y1, x0:x1] == 0) | comp
            wgt = np.where(near, np.clip(dark[y0:y1, x0:x1], 0, 1), 0.0)
            total = wgt.sum()
            yy, xx = np.mgrid[y0:y1, x0:x1]
            discs.append((float((wgt * (xx + 0.5)).sum() / total),
                          float((wgt * (yy + 0.5)).sum() / total), math.sqrt(total / math.pi)))
        else:
            cx, cy, r, _ = fit
            discs.append((cx + x0, cy + y0, r))
    return discs, pits


def _fit_circle(pts: np.ndarray) -> tuple[float, float, float, float] | None:
    """Least-squares circle through points ``(N, 2)``: centre, radius, rms residual.

    An algebraic (Kasa) fit started, then Gauss-Newton on the geometric distances.
    """
    if len(pts) < 3:
        return None
    x, y = pts[:, 0], pts[:, 1]
    A = np.column_stack([x, y, np.ones_like(x)])
    sol = np.linalg.lstsq(A, x**2 + y**2, rcond=None)[0]
    cx, cy = sol[0] / 2, sol[1] / 2
    r = math.sqrt(max(sol[2] + cx**2 + cy**2, 1e-12))
    for _ in range(10):
        dx, dy = x - cx, y - cy
        d = np.hypot(dx, dy) + 1e-12
        J = np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])
        res = d - r
        step = np.linalg.lstsq(J, -res, rcond=None)[0]
        cx, cy, r = cx + step[0], cy + step[1], r + step[2]
        if np.abs(step).max() < 1e-6:
            break
    res = np.hypot(x - cx, y - cy) - r
    # Contour pixels of a binary disc lie half a pixel inside its true edge.
    return float(cx), float(cy), float(r + 0.5), float(np.sqrt((res**2).mean()))


def _arc_span(pts: np.ndarray, fit) -> float:
    """Angle (radians) of the circle covered by the points (to refuse a fit to a short arc)."""
    ang = np.sort(np.arctan2(pts[:, 1] + 0.5 - fit[1], pts[:, 0] + 0.5 - fit[0]))
    if len(ang) < 2:
        return 0.0
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]))
    return float(2 * np.pi - gaps.max())


# ---------------------------------------------------------------------------- ball and goal
def _find_ball(image: np.ndarray, view: BoardView, region: np.ndarray, radius: float
               ) -> np.ndarray | None:
    """The ball's board position (at its centre's height), or None when not on the board."""
    from vision.tracking import detect_ball

    det = detect_ball(image, view, radius, region=region)
    return None if det is None else det.position


def _goal_mask(image: np.ndarray) -> np.ndarray:
    """``(H, W)`` bool: pixels of the green goal pad's colour."""
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    return (hsv[..., 0] >= 45) & (hsv[..., 0] <= 85) & (hsv[..., 1] >= 120) & (hsv[..., 2] >= 60)


def _find_goal(image: np.ndarray, view: BoardView, region: np.ndarray) -> np.ndarray | None:
    """The green goal pad's centre on the plate, or None."""
    mask = (_goal_mask(image) & region).astype(np.uint8)
    n, _, stats, cents = cv2.connectedComponentsWithStats(mask, 8)
    if n < 2:
        return None
    i = 1 + int(np.argmax(stats[1:, 4]))
    if stats[i, 4] < 20:
        return None
    return view.to_board(cents[i][None], 0.0)[0]


# ---------------------------------------------------------------------------- the maze
def _to_metres(rects: np.ndarray, raster: Raster) -> np.ndarray:
    """Raster-unit rectangles ``(c0, r0, c1, r1)`` -> world ``(x0, y0, x1, y1)`` metres."""
    if not len(rects):
        return np.zeros((0, 4))
    c0, r0, c1, r1 = np.asarray(rects, float).T
    res = raster.res
    out = np.column_stack([raster.x0 + c0 * res, raster.y0 - r1 * res,
                           raster.x0 + c1 * res, raster.y0 - r0 * res])
    hw, hh = -raster.x0, raster.y0
    out[:, [0, 2]] = np.clip(out[:, [0, 2]], -hw, hw)
    out[:, [1, 3]] = np.clip(out[:, [1, 3]], -hh, hh)
    return out


def grid_cell_for(size) -> float:
    """The seen maze's grid-view cell: 1 mm, coarser (in 0.5 mm steps) for a board of more than
    :data:`MAX_GRID_CELLS` millimetre cells, so that a planner's raster of it stays small."""
    cell = math.sqrt(size[0] * size[1] / MAX_GRID_CELLS)
    return max(1e-3, math.ceil(cell / 5e-4 - 1e-9) * 5e-4)


def _build(size, walls, holes, pits, ball, goal, ball_radius: float, name: str) -> Maze:
    """The maze; holes a hair into a wall are shrunk to touch it, start and goal kept where the
    ball fits."""
    from maze.geometry import Geometry

    g = Geometry(size, walls)
    holes = np.asarray(holes, float).reshape(-1, 3).copy()
    keep = []
    for i, (x, y, r) in enumerate(holes):
        d = float(g.wall_distance(np.array([x, y]), edge=False))
        lim = min(d, size[0] / 2 - abs(x), size[1] / 2 - abs(y))
        if lim < r - HOLE_WALL_SLACK:
            logger.warning("dropping a dark disc at (%.4f, %.4f) m (radius %.2f mm): it overlaps "
                           "a wall by %.2f mm", x, y, r * 1e3, (r - lim) * 1e3)
            continue
        holes[i, 2] = min(r, lim - 1e-6)
        keep.append(i)
    holes = holes[keep]
    seen = Geometry(size, walls, holes, pits)
    points = {}
    for what, p in (("start", ball), ("goal", goal)):
        if p is None:
            points[what] = None
            continue
        q = seen.nearest_fit(p, ball_radius + 1e-6) if what == "start" else p
        ok = q is not None and np.linalg.norm(q - p) < ball_radius and bool(
            seen.fits(q, ball_radius if what == "start" else 0.0))
        points[what] = q if ok else None
    try:
        return Maze.from_geometry(size, walls, holes, points["start"], points["goal"],
                                  name=name, pits=pits, ball_radius=ball_radius,
                                  grid_cell=grid_cell_for(size), source="<camera image>")
    except LayoutError:
        return Maze.from_geometry(size, walls, holes, name=name, pits=pits,
                                  ball_radius=ball_radius, grid_cell=grid_cell_for(size),
                                  source="<camera image>")
