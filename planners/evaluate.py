"""Graph-quality metrics, measured independently of the planner that built the graph.

The reference length of a query is the exact shortest path of the ball centre, approximated by a
visibility graph over the C-space's rounded corners: a shortest path among obstacles grown by
discs runs along straight segments tangent to the grown boundaries and along their circular
arcs (around a wall's corner a quarter circle of radius ``clearance``, around a round hole the
circle of radius ``r + hole_clearance``, around a square hole's corner one of radius
``hole_clearance``). Each arc is sampled every ``dtheta`` at radius ``R / cos(dtheta / 2)``, so
that the chords between neighbouring samples stay outside the arc; the vertices are the samples
that keep the clearances, the edges the pairs the exact engine joins that leave both ends
nearly tangent (and neighbours on one arc). The polygon around each arc is longer than the arc
by at most ``1 / cos(dtheta / 2)`` and lies outside it, so the reference is a valid path and at
most that factor longer than the exact optimum (``dtheta = 2 pi / 64``: 0.12 %): a planned path
can come out a hair shorter than the reference.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planners.cspace import CSpace
from planners.graph import NoPath, WaypointGraph

ARC_SAMPLES = 64  # samples per full circle of the reference's arcs
MAX_VERTICES = 6_000  # fewer samples per circle on layouts with very many corners


def arc_vertices(cspace: CSpace, per_circle: int = ARC_SAMPLES
                 ) -> tuple[np.ndarray, np.ndarray, int]:
    """Samples on the C-space's rounded boundaries that keep the clearances.

    Returns:
        ``(points, normals, n)``: ``(V, 2)`` world points, the unit outward normal of the arc at
        each (from the arc's centre), and the samples per full circle used (``per_circle``,
        halved until at most :data:`MAX_VERTICES` samples are drawn).
    """
    g, c, hc = cspace.geometry, cspace.clearance, cspace.hole_clearance
    arcs = []  # (centre x, centre y, radius, angle0, angle1)
    for boxes, r in ((g.walls, c), (g.pits, hc)):
        for x0, y0, x1, y1 in boxes:
            arcs += [(x1, y1, r, 0.0, 0.5 * math.pi), (x0, y1, r, 0.5 * math.pi, math.pi),
                     (x0, y0, r, math.pi, 1.5 * math.pi), (x1, y0, r, 1.5 * math.pi, 2 * math.pi)]
    for x, y, r in g.holes:
        arcs.append((x, y, r + hc, 0.0, 2 * math.pi))
    if not arcs:
        return np.zeros((0, 2)), np.zeros((0, 2)), per_circle
    arcs = np.array(arcs, dtype=float)
    full = arcs[:, 4] - arcs[:, 3] > math.pi
    total = lambda n: int(((arcs[:, 4] - arcs[:, 3]) / (2 * math.pi) * n + 1).sum())  # noqa: E731
    n = per_circle
    while n > 8 and total(n) > MAX_VERTICES:
        n //= 2
    dtheta = 2 * math.pi / n
    pts, nrm = [], []
    for (x, y, r, a0, a1), closed in zip(arcs, full, strict=True):
        k = max(1, int(round((a1 - a0) / dtheta)))
        th = a0 + np.arange(k + (0 if closed else 1)) * ((a1 - a0) / k)
        u = np.stack([np.cos(th), np.sin(th)], axis=1)
        rad = r / math.cos(min(dtheta, (a1 - a0) / k) / 2.0) + 1e-7 if r > 0 else 1e-7
        pts.append(np.array([x, y]) + rad * u)
        nrm.append(u)
    pts, nrm = np.vstack(pts), np.vstack(nrm)
    ok = cspace.is_free(pts)
    return pts[ok], nrm[ok], n


class Reference:
    """Exact-ish shortest lengths of the ball centre (a visibility graph over the rounded
    corners of the C-space; see the module docstring for the error bound).

    Attributes:
        pts: ``(V, 2)`` vertices, metres.
        bound: the factor by which a reference length may exceed the exact one.
    """

    def __init__(self, cspace: CSpace, per_circle: int = ARC_SAMPLES):
        self.cs = cspace
        self.pts, self.nrm, n_circle = arc_vertices(cspace, per_circle)
        v = len(self.pts)
        self.bound = 1.0 / math.cos(math.pi / n_circle)
        tol = math.sin(4 * math.pi / n_circle)  # "nearly tangent": within two samples' turn
        edges = []
        if v > 1:
            for start in range(0, v, 512):  # bound the (512, V) temporaries
                i = np.arange(start, min(start + 512, v))
                d = self.pts[None, :, :] - self.pts[i, None, :]
                length = np.linalg.norm(d, axis=2)
                u = d / np.maximum(length, 1e-15)[..., None]
                ti = np.abs((u * self.nrm[i, None, :]).sum(axis=2)) <= tol
                tj = np.abs((u * self.nrm[None, :, :]).sum(axis=2)) <= tol
                cand = ti & tj & (np.arange(v)[None, :] > i[:, None])
                a, b = np.nonzero(cand)
                edges.append(np.stack([i[a], b], axis=1))
        e = np.vstack(edges) if edges else np.zeros((0, 2), dtype=int)
        ok = cspace.line_of_sight(self.pts[e[:, 0]], self.pts[e[:, 1]]) if len(e) else \
            np.zeros(0, bool)
        e = e[ok]
        w = np.linalg.norm(self.pts[e[:, 0]] - self.pts[e[:, 1]], axis=1)
        self._coo = coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                               shape=(v, v))

    def lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """``(P,)`` shortest lengths between point pairs ``(P, 2)``, metres (inf when not
        joined)."""
        starts = np.atleast_2d(starts)
        goals = np.atleast_2d(goals)
        v = len(self.pts)
        direct = self.cs.line_of_sight(starts, goals)
        out = np.where(direct, np.linalg.norm(goals - starts, axis=1), np.inf)
        if v == 0:
            return out
        for k in np.nonzero(~direct)[0]:
            a = np.broadcast_to(starts[k], (v, 2))
            b = np.broadcast_to(goals[k], (v, 2))
            sa = self.cs.line_of_sight(a, self.pts)
            sb = self.cs.line_of_sight(b, self.pts)
            if not (sa.any() and sb.any()):
                continue
            da = np.linalg.norm(self.pts - starts[k], axis=1)
            db = np.linalg.norm(self.pts - goals[k], axis=1)
            # one Dijkstra from a virtual source joined to what the start sees
            src = np.flatnonzero(sa)
            aug = coo_matrix((np.r_[self._coo.data, da[src]],
                              (np.r_[self._coo.row, np.full(len(src), v)],
                               np.r_[self._coo.col, src])), shape=(v + 1, v + 1))
            dist = dijkstra(aug.tocsr(), directed=True, indices=v)[:v]
            out[k] = float(np.min(dist[sb] + db[sb]))
        return out


def sample_pairs(cspace: CSpace, n_pairs: int, rng: np.random.Generator):
    """``n_pairs`` start/goal world points drawn uniformly over the free pixels (keeping the
    clearances exactly), each goal in the same free component as its start.

    Returns:
        ``(starts, goals)``, each ``(n_pairs, 2)``.
    """
    free = np.argwhere(cspace.free_px)
    s = free[rng.integers(len(free), size=n_pairs)]
    lab = cspace.labels[free[:, 0], free[:, 1]]
    order = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[order], np.arange(cspace.n_components + 2))
    ls = cspace.labels[s[:, 0], s[:, 1]]
    lo, hi = bounds[ls], bounds[ls + 1]
    g = free[order[lo + (rng.random(n_pairs) * (hi - lo)).astype(int)]]

    def jitter(m: np.ndarray) -> np.ndarray:
        pts = cspace.to_world(m + rng.uniform(0.0, 1.0, size=m.shape))
        bad = ~cspace.is_free(pts)
        pts[bad] = cspace.px_centre(m[bad])
        return pts

    return jitter(s), jitter(g)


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
        dict with ``nodes``, ``edges``, ``build_time_s``, ``coverage`` (share of 200 random free
        points that see a node), ``pair_success`` (share of pairs ``plan`` joins), ``path_ratio``
        and ``path_ratio_shortcut`` (mean planned / reference length over the joined pairs that
        do not see each other directly; ``*_median`` the medians), ``path_valid`` (share of
        planned paths whose every segment keeps both clearances, by the exact engine),
        ``min_clearance_m`` / ``min_hole_clearance_m`` (the least any planned path kept),
        ``edge_validity`` (share of edges the exact engine accepts), ``plan_ms`` (mean query
        time) and ``foveal_steps`` where it applies.
    """
    cs = graph.cspace
    if maze is not cs.maze and (maze.shape != cs.maze.shape or not np.array_equal(
            maze.walls, cs.maze.walls)):
        raise ValueError(f"graph {graph.name!r} was built on another layout than {maze.name!r}")
    rng = np.random.default_rng(seed)
    ref = reference if reference is not None else Reference(cs)
    starts, goals = sample_pairs(cs, int(n_pairs), rng)
    best = ref.lengths(starts, goals)
    direct = cs.line_of_sight(starts, goals)
    ok, valid, raw, short = 0, 0, [], []
    least = [np.inf, np.inf]
    t0 = time.perf_counter()
    for s, g, b, d in zip(starts, goals, best, direct, strict=True):
        try:
            path = graph.plan(s, g)
        except NoPath:
            continue
        ok += 1
        valid += bool(cs.line_of_sight(path[:-1], path[1:]).all())
        wall, hole = cs.clearances_of(path[:-1], path[1:])
        least = [min(least[0], float(wall.min())), min(least[1], float(hole.min()))]
        if not d and np.isfinite(b) and b > 0:
            raw.append(_length(path) / b)
            short.append(_length(graph.shortcut(path)) / b)
    plan_s = (time.perf_counter() - t0) / max(len(starts), 1)
    probes = cs.sample(np.random.default_rng(seed + 1), 200)
    covered = np.mean([len(graph.visible_nodes(p)[0]) > 0 for p in probes])
    e = graph.edges
    edge_ok = cs.line_of_sight(graph.nodes[e[:, 0]], graph.nodes[e[:, 1]]) if len(e) else []
    out = {
        "planner": graph.name, "maze": maze.name, "nodes": int(len(graph.nodes)),
        "edges": int(len(e)), "build_time_s": float(graph.stats.get("build_time_s", np.nan)),
        "coverage": float(covered), "pair_success": ok / max(len(starts), 1),
        "path_ratio": float(np.mean(raw)) if raw else float("nan"),
        "path_ratio_shortcut": float(np.mean(short)) if short else float("nan"),
        "path_ratio_median": float(np.median(raw)) if raw else float("nan"),
        "path_ratio_shortcut_median": float(np.median(short)) if short else float("nan"),
        "path_valid": valid / max(ok, 1),
        "min_clearance_m": least[0], "min_hole_clearance_m": least[1],
        "edge_validity": float(np.mean(edge_ok)) if len(e) else 1.0,
        "plan_ms": plan_s * 1000.0, "pairs": int(len(starts)),
    }
    if "foveal_steps" in graph.stats:
        out["foveal_steps"] = int(graph.stats["foveal_steps"])
    return out
