"""vision/rectangles.py: soft masks of walls -> rectangles with sub-pixel edges."""

from __future__ import annotations

import numpy as np

from vision.rectangles import rectangles


def soft_mask(shape: tuple[int, int], boxes) -> np.ndarray:
    """Exact coverage of each pixel by the union of boxes ``(c0, r0, c1, r1)`` (raster units,
    disjoint boxes), as a sensor integrating light would see it."""
    out = np.zeros(shape)
    cols = np.arange(shape[1])
    rows = np.arange(shape[0])
    for c0, r0, c1, r1 in boxes:
        cx = np.clip(np.minimum(cols + 1, c1) - np.maximum(cols, c0), 0, 1)
        cy = np.clip(np.minimum(rows + 1, r1) - np.maximum(rows, r0), 0, 1)
        out += cy[:, None] * cx[None, :]
    return np.clip(out, 0, 1)


def test_two_wall_ends_a_pixel_and_a_half_apart_keep_their_own_edges():
    # A long wall ending at x = 60.3 and a short one below it starting at 58.7: their ends lie
    # in one group of column boundaries, yet each keeps its own sub-pixel edge.
    boxes = [(5.0, 10.4, 60.3, 28.6), (58.7, 50.2, 95.0, 66.7)]
    soft = soft_mask((80, 100), boxes)
    rects, _ = rectangles(soft > 0.5, soft, min_run=6, min_size=4)
    assert len(rects) == 2
    got = rects[np.argsort(rects[:, 1])]
    assert np.abs(got - np.array(boxes)).max() < 0.1


def test_a_hidden_junction_corner_continues_from_beyond_the_band():
    # Wall A (columns 10-20) and wall B (columns 20-50, rows 20-30) meet in a T; the corner
    # below B beside A (columns 20-23, rows 30-34) shows wall in the mask (a camera sees A's
    # side and B's leaning top there) and is unknown. Walls C and D elsewhere put grid lines
    # at column 23 and row 34, so the corner is a grid cell unknown whole.
    boxes = [(10, 5, 20, 55), (20, 20, 50, 30), (23, 45, 30, 55), (40, 34, 55, 40)]
    soft = soft_mask((60, 60), boxes)
    soft[30:34, 20:23] = 1.0
    valid = np.ones(soft.shape, bool)
    valid[30:34, 20:23] = False
    across = np.zeros(soft.shape, np.int8)
    across[~valid] = 1  # A's side faces +x: what it hides continues from larger columns

    def covered(rects) -> bool:
        return any(c0 <= 21.5 <= c1 and r0 <= 32 <= r1 for c0, r0, c1, r1 in rects)

    rects, (xs, ys) = rectangles(soft > 0.5, soft, valid, min_run=6, min_size=2, across=across)
    assert np.isclose(xs, 23).any() and np.isclose(ys, 34).any()
    assert not covered(rects)  # the plate beyond the band: no phantom in the corner
    assert np.isclose(soft_mask((60, 60), rects), soft_mask((60, 60), boxes)).all()
    # Without a direction a hidden cell takes any inside neighbour: the corner fills.
    old, _ = rectangles(soft > 0.5, soft, valid, min_run=6, min_size=2)
    assert covered(old)
