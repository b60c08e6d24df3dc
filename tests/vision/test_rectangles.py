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
