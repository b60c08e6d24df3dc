"""Geodesic distances of the ball centre: the shortest way around walls and holes, in metres.

The dense reward of the env (``reward_type="dense"``) is minus this distance to the goal, not
the straight line, which on a maze points through walls.

Where the ball centre may be is the C-space of :mod:`maze.geometry`: walls and the board's
frame grown by ``clearance``, holes by ``hole_clearance``. Its obstacles are convex (rectangles
with rounded corners, discs), and a shortest path among convex obstacles is straight except
where it wraps around an obstacle. Each obstacle is replaced by a circumscribed polygon (every
arc by tangent chords at most ``arc_step_deg`` apart), and the shortest path among those
polygons runs along a *reduced visibility graph* (Lozano-Perez and Wesley 1979; de Berg et al.,
"Computational Geometry", ch. 15): straight segments between polygon vertices whose line
supports both polygons there, and the polygon edges. Every segment is checked with the one
exact line-of-sight engine (:meth:`maze.geometry.Geometry.segment_clear`), so every distance is
the length of a path that keeps the clearances; it exceeds the true geodesic by at most
``R (2 tan(t/2) - t)`` per arc step ``t`` wrapped around an arc of radius ``R`` (0.05 mm per
22.5 degrees on a 7.5 mm hole, :attr:`Geodesic.step_error`).

Queries are batched: pairs in straight sight of each other get their Euclidean distance from one
vectorised sight test; the others go through the graph (candidate first and last vertices:
those whose line to the point supports their polygon, checked in one more call).

Only :mod:`maze.geometry` is used: nothing here imports the planners.
"""

from __future__ import annotations

import math

import numpy as np

NODE_SLACK = 1e-5  # m: polygon vertices sit this far beyond the exact grown boundary


def _ring(centre, radius: float, a0: float, a1: float, step: float) -> np.ndarray:
    """Vertices of a polygon circumscribed about the arc of ``radius`` from angle ``a0`` to
    ``a1`` (radians, counter-clockwise): tangent points every ``<= step``, vertices between."""
    n = max(1, int(math.ceil((a1 - a0) / step - 1e-9)))
    t = (a1 - a0) / n
    ang = a0 + t * (np.arange(n) + 0.5)
    r = radius / math.cos(t / 2.0)
    return np.asarray(centre, dtype=float) + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)


class Geodesic:
    """Shortest-path distances of the ball centre on one board at given clearances.

    Args:
        geometry: the board (:class:`maze.geometry.Geometry`, ``maze.geometry``).
        clearance: metres the centre keeps from walls and the frame.
        hole_clearance: metres the centre keeps outside every hole's edge.
        arc_step_deg: the largest angle between two tangent chords of an arc, degrees.

    Attributes:
        nodes: ``(N, 2)`` graph vertices, m (those where the ball fits).
        dist: ``(N, N)`` shortest distances between vertices, m (``inf``: not connected).
        step_error: the largest excess over the true geodesic per arc step, m.
        unreachable: the distance reported between points no path joins (or a point where
            the ball cannot be), m: the longest finite vertex distance plus the board's
            diagonal, so it exceeds every real distance.
    """

    def __init__(self, geometry, clearance: float, hole_clearance: float = 0.0,
                 arc_step_deg: float = 22.5) -> None:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import shortest_path

        if not (math.isfinite(arc_step_deg) and 1.0 <= arc_step_deg <= 90.0):
            raise ValueError(f"arc_step_deg must lie in [1, 90] degrees, got {arc_step_deg!r}")
        self.geometry = g = geometry
        self.clearance, self.hole_clearance = float(clearance), float(hole_clearance)
        step = math.radians(arc_step_deg)
        rings = []
        radii = [0.0]
        for boxes, c in ((g.walls, self.clearance), (g.pits, self.hole_clearance)):
            c = c + NODE_SLACK
            radii.append(c)
            for x0, y0, x1, y1 in np.asarray(boxes, dtype=float).reshape(-1, 4):
                rings.append(np.vstack([
                    _ring((x1, y1), c, 0.0, math.pi / 2, step),
                    _ring((x0, y1), c, math.pi / 2, math.pi, step),
                    _ring((x0, y0), c, math.pi, 1.5 * math.pi, step),
                    _ring((x1, y0), c, 1.5 * math.pi, 2 * math.pi, step)]))
        for x, y, r in np.asarray(g.holes, dtype=float).reshape(-1, 3):
            big = r + self.hole_clearance + NODE_SLACK
            radii.append(big)
            rings.append(_ring((x, y), big, 0.0, 2 * math.pi, step))
        self.step_error = max(radii) * (2.0 * math.tan(step / 2.0) - step)
        pts, prev, nxt = [], [], []
        for ring in rings:
            pts.append(ring)
            prev.append(np.roll(ring, 1, axis=0))
            nxt.append(np.roll(ring, -1, axis=0))
        if pts:
            P, Pm, Pp = np.vstack(pts), np.vstack(prev), np.vstack(nxt)
        else:
            P = Pm = Pp = np.zeros((0, 2))
        keep = g.fits(P, self.clearance, self.hole_clearance) if len(P) else np.zeros(0, bool)
        self.nodes, self._prev, self._next = P[keep], Pm[keep], Pp[keep]
        n = len(self.nodes)
        # The longest chord between two vertices of one arc: a query point closer than this to a
        # vertex may sit in the thin band between an arc and its chords.
        self._near = 2.0 * max(radii) * math.tan(step / 2.0) / math.cos(step / 2.0)
        w, h = g.size
        diag = math.hypot(w, h)
        if n:
            i, j = np.triu_indices(n, 1)
            ok = self._supports(i, self.nodes[j]) & self._supports(j, self.nodes[i])
            i, j = i[ok], j[ok]
            clear = g.segment_clear(self.nodes[i], self.nodes[j], self.clearance,
                                    self.hole_clearance) if len(i) else np.zeros(0, bool)
            i, j = i[clear], j[clear]
            lengths = np.linalg.norm(self.nodes[i] - self.nodes[j], axis=1)
            graph = coo_matrix((lengths, (i, j)), shape=(n, n)).tocsr()
            self.dist, self.pred = shortest_path(graph, method="D", directed=False,
                                                 return_predecessors=True)
            self.edges = np.stack([i, j], axis=1)
        else:
            self.dist = np.zeros((0, 0))
            self.pred = np.zeros((0, 0), dtype=np.int32)
            self.edges = np.zeros((0, 2), dtype=int)
        finite = self.dist[np.isfinite(self.dist)]
        self.unreachable = (float(finite.max()) if len(finite) else 0.0) + diag

    # ------------------------------------------------------------------ candidates
    def _supports(self, idx: np.ndarray, towards: np.ndarray) -> np.ndarray:
        """Whether the line from vertex ``idx`` towards ``towards`` ``(..., 2)`` supports the
        vertex's polygon there (both neighbours on one side): a shortest path may turn there."""
        u = self.nodes[idx]
        d = towards - u
        a = self._prev[idx] - u
        b = self._next[idx] - u
        sa = d[..., 0] * a[..., 1] - d[..., 1] * a[..., 0]
        sb = d[..., 0] * b[..., 1] - d[..., 1] * b[..., 0]
        return sa * sb >= 0.0

    def _sight(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, N)`` distances from each point to each vertex it sees and may leave towards
        (``inf`` elsewhere), and ``(M,)`` whether any is seen."""
        m, n = len(points), len(self.nodes)
        out = np.full((m, n), np.inf)
        if not n or not m:
            return out, np.zeros(m, bool)
        all_idx = np.broadcast_to(np.arange(n), (m, n))
        cand = self._supports(all_idx, points[:, None, :])
        d = np.linalg.norm(self.nodes[None, :, :] - points[:, None, :], axis=2)
        cand |= d <= self._near
        r, c = np.nonzero(cand)
        clear = self.geometry.segment_clear(points[r], self.nodes[c], self.clearance,
                                            self.hole_clearance)
        out[r[clear], c[clear]] = d[r[clear], c[clear]]
        return out, np.isfinite(out).any(axis=1)

    # ------------------------------------------------------------------ queries
    def distance(self, a, b) -> np.ndarray | float:
        """Shortest-path lengths from ``a`` to ``b``, metres.

        Args:
            a: ``(2,)`` or ``(B, 2)`` points, m (world frame).
            b: the same shape (broadcast against ``a``).

        Returns:
            A float for ``(2,)`` inputs, else ``(B,)``; :attr:`unreachable` where no path
            joins the two (a point in a wall or a hole, or another free region).
        """
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        scalar = a.ndim == 1 and b.ndim == 1
        a2, b2 = np.broadcast_arrays(np.atleast_2d(a), np.atleast_2d(b))
        shape = a2.shape[:-1]
        a2, b2 = a2.reshape(-1, 2), b2.reshape(-1, 2)
        g = self.geometry
        out = np.linalg.norm(a2 - b2, axis=1)
        seen = g.segment_clear(a2, b2, self.clearance, self.hole_clearance) if len(a2) else \
            np.zeros(0, bool)
        fits = g.fits(np.vstack([a2, b2]), self.clearance, self.hole_clearance)
        both = fits[: len(a2)] & fits[len(a2):]
        out[~both] = self.unreachable
        rest = np.flatnonzero(both & ~seen)
        if len(rest):
            out[rest] = self._through_graph(a2[rest], b2[rest])
        out = out.reshape(shape)
        return float(out.reshape(-1)[0]) if scalar else out

    def _through_graph(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Distances of pairs not in sight of each other, through the vertices: the least
        ``|a - u| + dist(u, v) + |v - b|`` over the vertices ``u`` seen from ``a`` and ``v``
        seen from ``b`` (every point's sight lines tested in one call)."""
        pts, inverse = np.unique(np.vstack([a, b]), axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        sight, _ = self._sight(pts)
        ia, ib = inverse[: len(a)], inverse[len(a):]
        out = np.empty(len(a))
        for k in range(len(a)):
            da, db = sight[ia[k]], sight[ib[k]]
            u, v = np.flatnonzero(np.isfinite(da)), np.flatnonzero(np.isfinite(db))
            if not len(u) or not len(v):
                out[k] = self.unreachable
                continue
            best = (da[u, None] + self.dist[np.ix_(u, v)] + db[None, v]).min()
            out[k] = best if math.isfinite(best) else self.unreachable
        return out

    def to_goal(self, goal) -> GoalField:
        """Distances to one goal, fast for one point at a time (an env's step)."""
        return GoalField(self, goal)


class GoalField:
    """Geodesic distances to a fixed goal, one point at a time.

    The goal's side is solved once: every vertex's distance to the goal and the next point on
    its way there. A query tries the straight line, then the vertices the point may leave
    towards in increasing order of ``|p - u| + dist(u, goal)``, and stops at the first one it
    sees: that one is the shortest way. A vertex qualifies when the line to it supports its
    polygon and the way turns around that polygon there (a shortest path is taut: it bends
    only around an obstacle, towards it), which leaves few to test.
    """

    def __init__(self, geodesic: Geodesic, goal) -> None:
        self.geodesic = geo = geodesic
        self.goal = np.asarray(goal, dtype=np.float64).reshape(2)
        self.goal_fits = bool(geo.geometry.fits(self.goal, geo.clearance, geo.hole_clearance))
        sight, _ = geo._sight(self.goal[None])
        v = np.flatnonzero(np.isfinite(sight[0]))
        n = len(geo.nodes)
        self.after = np.tile(self.goal, (n, 1))  # the next point of each vertex's way
        if len(v) and self.goal_fits:
            via = geo.dist[:, v] + sight[0, v][None, :]
            last = v[np.argmin(via, axis=1)]
            self.to_goal = via.min(axis=1)
            nxt = geo.pred[last, np.arange(n)]
            moved = (nxt >= 0) & (last != np.arange(n))
            self.after[moved] = geo.nodes[nxt[moved]]
        else:
            self.to_goal = np.full(n, np.inf)
        self._inward = (geo._prev + geo._next) / 2.0 - geo.nodes
        self._rank = 16  # how many vertices the first sight test holds (grows as needed)

    def __call__(self, point) -> float:
        """The geodesic distance from ``point`` ``(2,)`` to the goal, metres.

        One sight test holds the straight line and the best vertices up to a little beyond
        the rank of the last answer (a rolling ball's way changes seldom from step to step);
        more follow only when all of those are hidden.
        """
        geo = self.geodesic
        g = geo.geometry
        p = np.asarray(point, dtype=np.float64).reshape(2)
        if not self.goal_fits or not bool(g.fits(p, geo.clearance, geo.hole_clearance)):
            return geo.unreachable
        n = len(geo.nodes)
        order = np.zeros(0, dtype=int)
        key = np.zeros(0)
        if n:
            d = np.linalg.norm(geo.nodes - p, axis=1)
            t1 = geo.nodes - p
            t2 = self.after - geo.nodes
            turn = t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0]
            side = t1[:, 0] * self._inward[:, 1] - t1[:, 1] * self._inward[:, 0]
            cand = (geo._supports(np.arange(n), p) & (turn * side >= 0.0)) | (d <= geo._near)
            key = np.where(cand, d + self.to_goal, np.inf)
            order = np.argsort(key)
            order = order[np.isfinite(key[order])]
        direct = float(math.hypot(*(p - self.goal)))
        s, chunk = 0, self._rank
        while s < max(len(order), 1):
            idx = order[s:s + chunk]
            ends = np.vstack([self.goal[None], geo.nodes[idx]]) if s == 0 else geo.nodes[idx]
            if not len(ends):
                break
            ok = g.segment_clear(np.broadcast_to(p, (len(ends), 2)), ends, geo.clearance,
                                 geo.hole_clearance)
            if s == 0:
                if ok[0]:
                    return direct
                ok = ok[1:]
            if ok.any():
                first = int(np.argmax(ok))
                self._rank = max(8, s + first + 8)
                return float(key[idx[first]])
            s, chunk = s + len(idx), 2 * chunk
        return geo.unreachable
