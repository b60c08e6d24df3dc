"""Graph-quality metrics, measured independently of the planner that built the graph.

The reference length of a query is the shortest any-angle path in the C-space, computed here
with a visibility graph: in a rectilinear C-space (the default square clearance) a shortest path
bends only at convex corners of the blocked pixels, so the vertices are the free pixel centres
diagonal to such corners, the edges every pair in line of sight, and a query joins start and
goal to the vertices they see. Using pixel centres rather than the corner points themselves makes
the reference a hair longer than the true optimum (at most about one pixel per bend), so a
ratio can dip just below 1.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planners.cspace import CSpace
from planners.graph import NoPath, WaypointGraph


def corner_pixels(cspace: CSpace) -> np.ndarray:
    """``(V, 2)`` free pixels diagonal to a convex corner of the blocked space."""
    f = np.pad(cspace.free_px, 1, constant_values=False)
    c = f[1:-1, 1:-1]
    out = np.zeros_like(c)
    for dr, dc in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        diag = f[1 + dr:f.shape[0] - 1 + dr, 1 + dc:f.shape[1] - 1 + dc]
        row = f[1 + dr:f.shape[0] - 1 + dr, 1:-1]
        col = f[1:-1, 1 + dc:f.shape[1] - 1 + dc]
        out |= c & ~diag & row & col
    return np.argwhere(out)


class Reference:
    """Shortest any-angle lengths in a C-space (visibility graph over corner pixels)."""

    def __init__(self, cspace: CSpace):
        self.cs = cspace
        self.pts = cspace.px_centre(corner_pixels(cspace))
        v = len(self.pts)
        i, j = np.triu_indices(v, k=1)
        ok = cspace.line_of_sight(self.pts[i], self.pts[j]) if v > 1 else np.zeros(0, bool)
        i, j = i[ok], j[ok]
        w = np.linalg.norm(self.pts[i] - self.pts[j], axis=1)
        graph = coo_matrix((w, (i, j)), shape=(v, v)).tocsr()
        self.dist = dijkstra(graph, directed=False) if v else np.zeros((0, 0))

    def lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """``(P,)`` shortest lengths, metres (inf when not joined)."""
        p, v = len(starts), len(self.pts)
        direct = self.cs.line_of_sight(starts, goals)
        out = np.where(direct, np.linalg.norm(goals - starts, axis=1), np.inf)
        if v == 0:
            return out

        def seen(q):
            a = np.repeat(q, v, axis=0)
            b = np.tile(self.pts, (p, 1))
            vis = self.cs.line_of_sight(a, b).reshape(p, v)
            d = np.linalg.norm(a - b, axis=1).reshape(p, v)
            return np.where(vis, d, np.inf)

        a, b = seen(starts), seen(goals)
        for k in np.nonzero(~direct)[0]:
            si, gi = np.isfinite(a[k]), np.isfinite(b[k])
            if si.any() and gi.any():
                sub = self.dist[np.ix_(si, gi)] + a[k, si][:, None] + b[k, gi][None, :]
                out[k] = sub.min()
        return out


def sample_pairs(cspace: CSpace, n_pairs: int, rng: np.random.Generator):
    """``n_pairs`` start/goal world points uniform over the free pixels, each goal in the same
    free component as its start. Returns ``(starts, goals)``, each ``(n_pairs, 2)``."""
    free = np.argwhere(cspace.free_px)
    s = free[rng.integers(len(free), size=n_pairs)]
    lab = cspace.labels[free[:, 0], free[:, 1]]
    order = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[order], np.arange(cspace.n_components + 2))
    ls = cspace.labels[s[:, 0], s[:, 1]]
    lo, hi = bounds[ls], bounds[ls + 1]
    g = free[order[lo + (rng.random(n_pairs) * (hi - lo)).astype(int)]]
    jit = lambda m: cspace.to_world(m + rng.uniform(0.05, 0.95, size=m.shape))  # noqa: E731
    return jit(s), jit(g)


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def evaluate(graph: WaypointGraph, maze, n_pairs: int = 200, seed: int = 0,
             reference: Reference | None = None) -> dict:
    """Quality of a waypoint graph on its layout.

    Args:
        graph: the graph (its own C-space is used for every check).
        maze: the layout (must be the one the graph was built on).
        n_pairs: random start/goal pairs.
        seed: seed of the pairs.
        reference: a precomputed :class:`Reference` for this C-space (to share it between
            graphs of the same layout).

    Returns:
        dict with ``nodes``, ``edges``, ``build_time_s``, ``coverage`` (share of free cells whose
        nearest free point sees a node), ``pair_success`` (share of pairs ``plan`` joins),
        ``path_ratio`` and ``path_ratio_shortcut`` (mean planned / reference length over the
        joined pairs that do not see each other directly), ``path_valid`` (share of planned paths
        whose every segment is in line of sight), ``edge_validity`` (share of edges in line of
        sight with clearance), ``plan_ms`` (mean query time) and ``foveal_steps`` where it
        applies.
    """
    cs = graph.cspace
    if maze.shape != cs.maze.shape or not np.array_equal(maze.walls, cs.maze.walls):
        raise ValueError(f"graph {graph.name!r} was built on another layout than {maze.name!r}")
    rng = np.random.default_rng(seed)
    ref = reference if reference is not None else Reference(cs)
    starts, goals = sample_pairs(cs, int(n_pairs), rng)
    best = ref.lengths(starts, goals)
    direct = cs.line_of_sight(starts, goals)
    ok, valid, raw, short = 0, 0, [], []
    t0 = time.perf_counter()
    for s, g, b, d in zip(starts, goals, best, direct, strict=True):
        try:
            path = graph.plan(s, g)
        except NoPath:
            continue
        ok += 1
        valid += bool(cs.line_of_sight(path[:-1], path[1:]).all())
        if not d and np.isfinite(b) and b > 0:
            raw.append(_length(path) / b)
            short.append(_length(graph.shortcut(path)) / b)
    plan_s = (time.perf_counter() - t0) / max(len(starts), 1)
    cells = maze.free_cells()
    probes = np.array([cs.nearest_free(p) for p in maze.cell_to_world(cells)])
    covered = np.mean([len(graph.visible_nodes(p)[0]) > 0 for p in probes]) if len(probes) else 0
    e = graph.edges
    edge_ok = cs.line_of_sight(graph.nodes[e[:, 0]], graph.nodes[e[:, 1]]) if len(e) else []
    out = {
        "planner": graph.name, "maze": maze.name, "nodes": int(len(graph.nodes)),
        "edges": int(len(e)), "build_time_s": float(graph.stats.get("build_time_s", np.nan)),
        "coverage": float(covered), "pair_success": ok / max(len(starts), 1),
        "path_ratio": float(np.mean(raw)) if raw else float("nan"),
        "path_ratio_shortcut": float(np.mean(short)) if short else float("nan"),
        "path_valid": valid / max(ok, 1),
        "edge_validity": float(np.mean(edge_ok)) if len(e) else 1.0,
        "plan_ms": plan_s * 1000.0, "pairs": int(len(starts)),
    }
    if "foveal_steps" in graph.stats:
        out["foveal_steps"] = int(graph.stats["foveal_steps"])
    return out
