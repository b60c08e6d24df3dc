"""vision/mapping.py: the map from one frame, on real, seeded PyBullet renders."""

from __future__ import annotations

import cv2
import gymnasium as gym
import numpy as np
import pytest

import maze as _maze  # noqa: F401  (registers the env ids)
from maze import LayoutError, Maze
from tests.vision.conftest import MM, POSES, TRACK_CAMERA, nearest, render, wall_iou
from vision import BoardNotFound, map_from_file, map_from_image, see_board


# ---------------------------------------------------------------------------- the map
@pytest.mark.parametrize("pose", list(POSES))
def test_map_of_a_board_of_strips_and_round_holes(strips, frames, pose):
    img, board = frames[pose]
    seen = map_from_image(img, strips.size_m)
    g, s = strips.geometry, seen.geometry
    assert seen.is_board and seen.size_m == strips.size_m
    assert wall_iou(g.walls, s.walls) >= 0.97
    assert len(s.walls) <= 2 * len(g.walls) + 4  # few rectangles, not a pixel staircase
    assert len(s.holes) == len(g.holes) and len(s.pits) == 0  # every hole, no phantom
    match = nearest(g.holes, s.holes)
    assert np.linalg.norm(match[:, :2] - g.holes[:, :2], axis=1).max() < 1 * MM
    assert np.abs(match[:, 2] - g.holes[:, 2]).max() < 0.5 * MM
    # The ball is the start, the green pad the goal.
    assert np.linalg.norm(seen.start_xy - board.rest_point()) < 1.5 * MM
    assert np.linalg.norm(seen.goal_xy - strips.goal_xy) < 2 * MM


def test_map_of_a_grid_layout_with_square_holes(frames):
    true = Maze.named("holes")
    seen = map_from_image(frames["holes"][0], true.size_m)
    g, s = true.geometry, seen.geometry
    assert wall_iou(g.walls, s.walls) >= 0.97
    assert len(s.holes) == 0 and len(g.pits) == 5
    assert wall_iou(g.pits, s.pits) >= 0.9  # the square holes' area, a hole maybe in parts


def test_plans_on_the_seen_map_hold_on_the_true_board(strips, frames):
    import planners

    seen = map_from_image(frames["from -y"][0], strips.size_m)
    r = 0.00635
    graph = planners.build("convex", seen, clearance=r + MM, seed=0)
    pts = strips.geometry.sample_fits(np.random.default_rng(0), 40, r + MM, MM)
    planned = 0
    for a, b in zip(pts[0::2], pts[1::2], strict=True):
        try:
            path = graph.plan(a, b)
        except planners.NoPath:
            continue
        planned += 1
        assert strips.geometry.segment_clear(path[:-1], path[1:], r, 0.0).all()
    assert planned >= 10


def test_a_lens_is_undone_with_its_calibration_and_refused_without(strips, frames):
    img, board = frames["lens"]
    with pytest.raises(BoardNotFound, match="lens distortion not corrected"):
        map_from_image(img, strips.size_m)
    seen = map_from_image(img, strips.size_m, calibration=board.camera.calibration())
    assert wall_iou(strips.geometry.walls, seen.geometry.walls) >= 0.97
    assert len(seen.geometry.holes) == len(strips.geometry.holes)


def test_the_map_is_deterministic(strips):
    a, _ = render(strips, {**TRACK_CAMERA, "width": 640, "height": 480, "seed": 7})
    b, _ = render(strips, {**TRACK_CAMERA, "width": 640, "height": 480, "seed": 7})
    assert np.array_equal(a, b)
    m1, m2 = (map_from_image(x, strips.size_m).geometry for x in (a, a.copy()))
    assert np.array_equal(m1.walls, m2.walls) and np.array_equal(m1.holes, m2.holes)


@pytest.mark.parametrize("layout", ["classic", "small"])
def test_the_default_render_is_mapped(layout):
    """env.render()'s straight-down picture holds the whole board and all eight markers, so the
    map comes from it, on a board of 0.3 m and on a 5 x 5 maze of 2 cm cells alike."""
    true = (_maze.generate("backtracker", 5, 5, seed=0, cell_size=0.02) if layout == "small"
            else Maze.named(layout))
    env = gym.make("Labyrinth-v0", maze=true, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    env.close()
    seen = see_board(frame, true.size_m)
    assert seen.view.full  # all eight markers: one projection for every height
    assert wall_iou(true.geometry.walls, seen.maze.geometry.walls) >= 0.95


def test_a_file_is_mapped_and_a_bad_one_refused(strips, frames, tmp_path):
    path = tmp_path / "board.png"
    cv2.imwrite(str(path), frames["from -y"][0][:, :, ::-1])
    seen = map_from_file(path, strips.size_m)
    assert seen.name == "board"
    assert wall_iou(strips.geometry.walls, seen.geometry.walls) >= 0.97
    (tmp_path / "notes.png").write_text("not an image")
    with pytest.raises(LayoutError, match="not an image file"):
        map_from_file(tmp_path / "notes.png", strips.size_m)


# ---------------------------------------------------------------------------- bad input
def _cut(img):
    return np.ascontiguousarray(img[:, : int(img.shape[1] * 0.7)])


@pytest.mark.parametrize(("spoil", "match"), [
    (lambda img: np.full_like(img, 128), "no board in the image"),
    (lambda img: np.random.default_rng(0).integers(0, 256, img.shape, dtype=np.uint8),
     "no board in the image"),
    (_cut, "cut off at the image's edge"),
    (lambda img: cv2.GaussianBlur(img, (0, 0), 3.0), "blurred"),
    (lambda img: np.clip(img.astype(float) * 2.5, 0, 255).astype(np.uint8), "over-exposed"),
    (lambda img: (img * 0.12).astype(np.uint8), "under-exposed|no board"),
])
def test_bad_frames_are_refused_saying_why(strips, frames, spoil, match):
    with pytest.raises(BoardNotFound, match=match):
        map_from_image(spoil(frames["from -y"][0]), strips.size_m)


def test_a_wrong_size_is_refused(strips, frames):
    with pytest.raises(BoardNotFound, match="wrong size|fit no single camera"):
        map_from_image(frames["from -y"][0], (0.26, 0.231))


@pytest.mark.parametrize(("image", "match"), [
    ([[0, 0, 0]], "uint8 RGB array"), (np.zeros((64, 64), np.uint8), "shape"),
    (np.zeros((64, 64, 3), np.float32), "dtype"),
])
def test_a_bad_image_argument_is_refused(image, match):
    with pytest.raises(ValueError, match=match):
        map_from_image(image, (0.276, 0.231))


def test_see_board_keeps_its_working(strips, frames):
    seen = see_board(frames["from -y"][0], strips.size_m)
    assert seen.footprint.shape == seen.dark.shape == seen.raster.shape
    assert seen.rectified.shape == (*seen.raster.shape, 3)
    assert seen.notes["marker_rms_px"] < 0.2 and seen.view.full




# ---------------------------------------------------------------------------- precision
@pytest.fixture(scope="module")
def wooden_seen():
    """The wooden board (passages 0.3-0.4 mm a side) through the benchmark's realistic camera
    (3 x 3 rays per pixel, lens blur, read and photon noise), seen from +x+y so that the side
    of the wall at x = 49 mm faces the camera where another wall's top runs into it, the
    frame and the map read off it."""
    from experiments.bench_vision import MAP_CAMERA as REAL_CAMERA

    true = Maze.named("wooden")
    img, _ = render(true, {**REAL_CAMERA, **POSES["from +x+y"]})
    return true, img, map_from_image(img, true.size_m)


def test_wall_edges_and_holes_to_a_fraction_of_a_millimetre(wooden_seen):
    from vision.accuracy import edge_errors, hole_errors

    true, _, seen = wooden_seen
    e = edge_errors(true, seen)
    assert e.mean < 0.06 * MM and e.worst < 0.15 * MM
    h = hole_errors(true, seen)
    assert np.isfinite(h.centre).all() and h.phantoms == 0
    assert h.centre.max() < 0.2 * MM and np.abs(h.radius).max() < 0.1 * MM


@pytest.mark.slow
def test_a_t_junction_is_read_to_a_tenth_of_a_millimetre(wooden_seen):
    """The wall from (49, -77) to (58, -73) mm runs into the side of the wall at x = 44.5-49
    mm, which faces the camera: the image holds no edge at the corner (the tops' plane shows
    the side, the plate's plane the leaning top), and no wall may be seen there."""
    import shapely

    from vision.accuracy import edge_errors

    true, img, seen = wooden_seen
    corner = np.array([0.049, -0.077])
    e = edge_errors(true, seen)
    near = np.linalg.norm(e.points - corner, axis=1) < 2 * MM
    assert near.sum() >= 30 and e.true_to_seen[near].max() < 0.15 * MM
    seen_walls = shapely.union_all(shapely.box(*seen.geometry.walls.T))
    pocket = shapely.box(0.0491, -0.0795, 0.0515, -0.0771)  # the free corner beside both walls
    assert seen_walls.intersection(pocket).area < (0.1 * MM) * (2.4 * MM)
    again = map_from_image(img.copy(), true.size_m)  # the same frame, the same map
    assert np.array_equal(again.geometry.walls, seen.geometry.walls)


@pytest.mark.slow
def test_plans_with_a_fifth_of_a_millimetre_to_spare_hold_on_the_truth(wooden_seen):
    from vision.accuracy import plan_validity

    true, _, seen = wooden_seen
    v = plan_validity(true, seen, np.random.default_rng(0), pairs=50, extra=2e-4)
    assert v.pairs == 50 and v.through_passages >= 10
    assert v.valid >= 49


@pytest.mark.parametrize(("resolution", "why"), [(0.003, "coarser than the walls allow"),
                                                 (1e-6, "would not fit in memory")])
def test_a_map_resolution_the_walls_cannot_be_read_at_is_refused(strips, frames, resolution,
                                                                 why):
    img, _ = frames["from -y"]
    with pytest.raises(ValueError, match=f"resolution={resolution:.4g} m is outside.*{why}"):
        map_from_image(img, size=strips.size_m, resolution=resolution)
