"""Sampling baselines: probabilistic roadmaps and rapidly exploring random trees.

Reference, section 2.7.2 (PRM: uniform samples joined when they see each other; many points in
a tunnel, few in clutter) and 2.7.4 (RRT: a tree grown towards random points with a maximum step;
loop-free by construction). Samples are drawn uniformly over the free pixels of the C-space,
anywhere inside a pixel, and kept only where the ball centre keeps the clearances exactly; every
edge is checked with the exact engine.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planners.cspace import CSpace
from planners.graph import WaypointGraph

_FRACTIONS = np.array([1.0, 0.5, 0.25])
SAMPLES_PER_CELL = 4.0  # uniform samples per square of the free space's typical width
MIN_SAMPLES, MAX_SAMPLES = 200, 20_000
RRT_ITERATIONS_PER_SAMPLE = 8.0  # an RRT grows by at most one node per iteration


def typical_width(cspace: CSpace) -> float:
    """Twice the mean distance of a free pixel to the nearest blocked one, metres: the width
    of the free space where a random point lands (a corridor's width, a room's half side)."""
    import cv2

    d = cv2.distanceTransform(cspace.free_px.astype(np.uint8), cv2.DIST_L2, 3)
    return 2.0 * float(d[cspace.free_px].mean()) * cspace.res


def default_samples(cspace: CSpace) -> tuple[int, float]:
    """Uniform samples for a layout: :data:`SAMPLES_PER_CELL` per square of the typical width
    over the free area (within [:data:`MIN_SAMPLES`, :data:`MAX_SAMPLES`]), and that width.
    A sample sees about such a square; the narrowest gaps get the neck chains on top
    (:meth:`CSpace.neck_chains`)."""
    width = max(typical_width(cspace), cspace.res)
    area = float(cspace.free_px.sum()) * cspace.res**2
    n = int(np.clip(np.ceil(SAMPLES_PER_CELL * area / width**2), MIN_SAMPLES, MAX_SAMPLES))
    return n, width


def sample_free(cspace: CSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 2)`` world points uniform over the free pixels, each keeping the clearances
    exactly (:meth:`CSpace.sample`)."""
    return cspace.sample(rng, n)


def build_prm(cspace: CSpace, rng: np.random.Generator, samples: int | None = None, k: int = 10,
              radius: float | None = None) -> WaypointGraph:
    """PRM: ``samples`` uniform points, each joined to its ``k`` nearest neighbours (and, with
    ``radius`` metres, to every point that close) when they see each other. The points along
    the C-space's narrow necks (:meth:`CSpace.neck_chains`) are added to the samples.

    Args:
        samples: uniform samples; None scales them with the layout (:func:`default_samples`).
    """
    width = None
    if samples is None:
        samples, width = default_samples(cspace)
    pts = np.vstack([sample_free(cspace, rng, int(samples)), cspace.neck_chains()])
    tree = cKDTree(pts)
    kk = min(int(k) + 1, len(pts))
    _, nn = tree.query(pts, k=kk)
    nn = np.asarray(nn).reshape(len(pts), -1)
    pairs = np.stack([np.repeat(np.arange(len(pts)), kk), nn.ravel()], axis=1)
    if radius is not None:
        extra = tree.query_pairs(float(radius), output_type="ndarray")
        pairs = np.vstack([pairs, extra])
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    ok = cspace.line_of_sight(pts[pairs[:, 0]], pts[pairs[:, 1]])
    return WaypointGraph(cspace, pts, pairs[ok], ["sample"] * len(pts), "prm",
                         stats={"samples": int(samples), "k": int(k), "edges_checked": True,
                                "neck_points": int(len(pts) - int(samples)),
                                "typical_width_m": width})


def build_rrt(cspace: CSpace, rng: np.random.Generator, iterations: int | None = None,
              step: float | None = None) -> WaypointGraph:
    """RRT from a random root: each iteration draws a free point and steps at most ``step``
    metres from the nearest tree node towards it, as far as line of sight allows.

    Args:
        iterations: None for :data:`RRT_ITERATIONS_PER_SAMPLE` times the PRM's default samples
            (:func:`default_samples`), at most :data:`MAX_SAMPLES`.
        step: None for twice the free space's typical width (:func:`typical_width`).
    """
    if iterations is None or step is None:
        n, width = default_samples(cspace)
        if iterations is None:
            iterations = int(min(RRT_ITERATIONS_PER_SAMPLE * n, MAX_SAMPLES))
        step = 2.0 * width if step is None else step
    step = float(step)
    n_it = int(iterations)
    nodes = np.empty((n_it + 1, 2))
    nodes[0] = sample_free(cspace, rng, 1)[0]
    parent = np.full(n_it + 1, -1, dtype=np.int64)
    # the first targets run through the narrow necks' passages (uniform targets miss them)
    necks = cspace.neck_chains()
    targets = np.vstack([np.repeat(necks, 3, axis=0), sample_free(cspace, rng, n_it)])[:n_it]
    n = 1
    for q in targets:
        d = np.linalg.norm(nodes[:n] - q, axis=1)
        i = int(np.argmin(d))
        reach = min(step, d[i])
        if reach <= 0:
            continue
        # Extend as far as sight allows (the full step, or a half or a quarter of it): in a
        # corridor maze the nearest node usually faces a wall.
        cands = nodes[i] + (q - nodes[i])[None] * (reach / d[i] * _FRACTIONS[:, None])
        ok = cspace.line_of_sight(np.broadcast_to(nodes[i], cands.shape), cands)
        if ok.any():
            nodes[n] = cands[int(np.argmax(ok))]
            parent[n] = i
            n += 1
    edges = np.stack([parent[1:n], np.arange(1, n)], axis=1)
    return WaypointGraph(cspace, nodes[:n], edges, ["sample"] * n, "rrt",
                         stats={"iterations": n_it, "step_m": step, "tree_nodes": int(n),
                                "edges_checked": True})
