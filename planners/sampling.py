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


def sample_free(cspace: CSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 2)`` world points uniform over the free pixels, each keeping the clearances
    exactly (:meth:`CSpace.sample`)."""
    return cspace.sample(rng, n)


def build_prm(cspace: CSpace, rng: np.random.Generator, samples: int = 400, k: int = 10,
              radius: float | None = None) -> WaypointGraph:
    """PRM: ``samples`` uniform points, each joined to its ``k`` nearest neighbours (and, with
    ``radius`` metres, to every point that close) when they see each other. The points along
    the C-space's narrow necks (:meth:`CSpace.neck_chains`) are added to the samples."""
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
                                "neck_points": int(len(pts) - int(samples))})


def build_rrt(cspace: CSpace, rng: np.random.Generator, iterations: int = 1500,
              step: float = 0.04) -> WaypointGraph:
    """RRT from a random root: each iteration draws a free point and steps at most ``step``
    metres from the nearest tree node towards it, as far as line of sight allows."""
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
                         stats={"iterations": n_it, "tree_nodes": int(n), "edges_checked": True})
