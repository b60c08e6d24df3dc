"""The waypoint graph every planner builds, and path queries on it.

Reference, section 4.1.1: the map's connectivity is kept as an undirected graph whose vertices
are points on the board; a query joins the start and the goal to the nearest vertices they can
reach directly (inside the fovea where the planner has one) and searches the graph (Dijkstra).
Here edges carry their Euclidean length, so the returned path is the shortest one in the graph.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from maze.layout import Maze
from maze.numbers import plain
from planners.cspace import CSpace
from planners.search import astar_search

logger = logging.getLogger(__name__)

KINDS = ("centre", "gateway", "attraction", "sample", "cell", "fixation", "course")
_ATTACH_K = 16  # nearest nodes tried first when joining a query point to the graph
_REPAIRS = 4  # queries re-run after removing an edge the exact engine refuses


class NoPath(RuntimeError):
    """The goal cannot be reached from the start through the graph."""


# Subclasses that keep their own queries, by the key their saved form carries (a subclass
# registers itself here, so this module does not import its subclasses' modules).
GRAPH_KINDS: dict[str, type] = {}


class WaypointGraph:
    """Waypoints in world metres, undirected edges, and the C-space they were built on.

    Args:
        cspace: the configuration space (line-of-sight checks at query time).
        nodes: ``(N, 2)`` float world coordinates, metres.
        edges: ``(E, 2)`` int node indices (undirected; duplicates and self-loops are dropped).
        kinds: ``N`` node kinds, each one of :data:`KINDS`.
        name: the planner's name.
        stats: ``build_time_s``, ``foveal_steps`` (where it applies), ``regions``, ...
        regions: optional list of ``(M, 2)`` int ``(row, col)`` pixels of the C-space raster,
            one array per region, for drawing.
        fovea: side of the square fovea in metres, or None; queries then join start and goal
            only to nodes inside the fovea around them.
        search: ``"dijkstra"`` or ``"astar"`` (grid graphs searched with the octile heuristic).
    """

    def __init__(
        self, cspace: CSpace, nodes, edges, kinds, name: str = "graph",
        stats: dict | None = None, regions: list[np.ndarray] | None = None,
        fovea: float | None = None, search: str = "dijkstra",
    ) -> None:
        self.cspace = cspace
        self.nodes = np.asarray(nodes, dtype=float).reshape(-1, 2)
        e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        e = np.sort(e, axis=1)
        e = e[e[:, 0] != e[:, 1]]
        if len(e):
            n = max(len(self.nodes), int(e.max()) + 1)
            code = np.unique(e[:, 0] * n + e[:, 1])
            e = np.stack([code // n, code % n], axis=1)
        self.edges = e
        if len(self.edges) and (self.edges.min() < 0 or self.edges.max() >= len(self.nodes)):
            raise ValueError(f"edge index out of range for {len(self.nodes)} nodes")
        self.kinds = [str(k) for k in kinds]
        if len(self.kinds) != len(self.nodes):
            raise ValueError(f"{len(self.kinds)} kinds for {len(self.nodes)} nodes")
        unknown = sorted(set(self.kinds) - set(KINDS))
        if unknown:
            raise ValueError(f"unknown node kind(s) {unknown}; known: {', '.join(KINDS)}")
        if search not in ("dijkstra", "astar"):
            raise ValueError(f"search must be 'dijkstra' or 'astar', got {search!r}")
        self.name = name
        self.stats = dict(stats or {})
        self._regions = None if regions is None else [
            np.asarray(r, dtype=np.int32).reshape(-1, 2) for r in regions]
        self.decomposition = None  # set by the region planners (the pixels of each region)
        self.fovea = None if fovea is None else float(fovea)
        self.search = search
        self._tree = cKDTree(self.nodes) if len(self.nodes) else None
        self._adj = None
        self._coo = None

    # ------------------------------------------------------------------ basics
    @property
    def regions(self) -> list[np.ndarray]:
        """``(M, 2)`` int ``(row, col)`` pixels of each region of the C-space raster (drawing)."""
        if self._regions is None:
            dec = self.decomposition
            self._regions = [] if dec is None else list(dec.regions)
        return self._regions

    @property
    def lengths(self) -> np.ndarray:
        """``(E,)`` Euclidean edge lengths, metres."""
        return np.linalg.norm(self.nodes[self.edges[:, 0]] - self.nodes[self.edges[:, 1]], axis=1)

    def __repr__(self) -> str:
        return f"WaypointGraph({self.name!r}, {len(self.nodes)} nodes, {len(self.edges)} edges)"

    def _adjacency(self):
        if self._adj is None:
            n = len(self.nodes)
            w = np.maximum(self.lengths, 1e-12)
            i, j = self.edges[:, 0], self.edges[:, 1]
            self._adj = coo_matrix(
                (np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n, n)).tocsr()
        return self._adj

    # ------------------------------------------------------------------ queries
    def check_point(self, xy, what: str) -> np.ndarray:
        """Validate a query point: on the board and not inside a wall or a hole.

        Returns:
            ``(2,)`` float, the point itself.

        Raises:
            ValueError: naming ``what``, the point and the problem.
        """
        from planners.cspace import point_problem

        p = np.asarray(xy, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{what} must be a finite (x, y) point in metres, got {plain(xy)}")
        problem = point_problem(self.cspace, p, what)
        if problem:
            raise ValueError(problem)
        return p

    def visible_nodes(self, p) -> tuple[np.ndarray, np.ndarray]:
        """Nodes a free point ``(2,)`` can see (within the fovea, if any), nearest first.

        Returns:
            ``(ids, distances)``: int and float arrays (possibly empty).
        """
        n = len(self.nodes)
        if n == 0:
            return np.zeros(0, dtype=int), np.zeros(0)
        k = min(_ATTACH_K, n)
        d, ids = self._tree.query(p, k=k)
        ids, d = np.atleast_1d(ids), np.atleast_1d(d)
        for attempt in range(2):
            if self.fovea is not None:
                near = np.all(np.abs(self.nodes[ids] - p) <= self.fovea / 2 + 1e-9, axis=1)
                ids, d = ids[near], d[near]
            ok = self.cspace.line_of_sight(np.broadcast_to(p, (len(ids), 2)), self.nodes[ids])
            if ok.any() or attempt == 1 or k == n:
                return ids[ok], d[ok]
            # None of the nearest is visible: a wall may hide them; try every node.
            ids = np.arange(n)
            d = np.linalg.norm(self.nodes - p, axis=1)
            order = np.argsort(d, kind="stable")
            ids, d = ids[order], d[order]
        return ids[:0], d[:0]

    def _snap(self, p: np.ndarray, what: str) -> np.ndarray:
        """A point that keeps the clearances for ``p``: itself, or, when ``p`` lies in the
        clearance band along a wall or a hole (the ball cannot be planned there, but may start
        there), the nearest free pixel centre, reached by a segment that comes no closer to any
        obstacle than ``p`` already is.

        Raises:
            NoPath: no such point is in straight reach (naming ``what`` and the point).
        """
        cs = self.cspace
        if cs.is_free(p):
            return p
        q = cs.nearest_free(p)
        g = cs.geometry
        wall = min(cs.clearance, float(g.wall_distance(p))) * (1 - 1e-6)
        hole = min(cs.hole_clearance, float(g.hole_distance(p))) * (1 - 1e-6)
        if not g.segment_clear(p, q, wall, hole):
            raise NoPath(
                f"{what} ({p[0]:.4f}, {p[1]:.4f}) m lies in the clearance band "
                f"({float(g.wall_distance(p)) * 1000:.2f} mm from a wall, "
                f"{min(float(g.hole_distance(p)), 1.0) * 1000:.2f} mm from a hole; the plan "
                f"keeps {cs.clearance * 1000:.2f} / {cs.hole_clearance * 1000:.2f} mm) and no "
                f"point keeping the clearances is in straight reach")
        return q

    def plan(self, start_xy, goal_xy, shortcut: bool = False) -> np.ndarray:
        """Shortest path through the graph from ``start_xy`` to ``goal_xy``.

        Every segment of the returned path keeps both clearances of the C-space exactly (checked
        with the exact engine before it is returned), except the first (last) one when the start
        (goal) lies in the clearance band: that segment leads to the nearest point that keeps
        them and comes no closer to any obstacle than the start (goal) itself.

        Args:
            start_xy: ``(2,)`` world start, metres.
            goal_xy: ``(2,)`` world goal, metres.
            shortcut: drop waypoints the path can skip in a straight line of sight, then pull
                the path tight (:meth:`shortcut`).

        Returns:
            ``(K, 2)`` world points, ``start_xy`` first and ``goal_xy`` last.

        Raises:
            ValueError: start or goal outside the board or inside a wall or a hole (naming it).
            NoPath: the goal cannot be reached through the graph.
        """
        s0 = self.check_point(start_xy, "start")
        g0 = self.check_point(goal_xy, "goal")
        s, g = self._snap(s0, "start"), self._snap(g0, "goal")
        ls, lg = self.cspace.component(np.stack([s, g]))
        if ls == 0 or lg == 0 or ls != lg:
            raise NoPath(f"goal {plain(g0)} lies in another free region than start {plain(s0)}")
        for _ in range(_REPAIRS):
            core = np.stack([s, g]) if self.cspace.line_of_sight(s, g) else self._graph_path(s, g)
            if shortcut:
                core = self.shortcut(core)
            bad = ~self.cspace.line_of_sight(core[:-1], core[1:])
            if not bad.any():
                break
            # An edge that the exact engine refuses (not expected: edges are checked when built
            # or clear by construction) is removed, and the query runs again.
            self._drop_segments(core[:-1][bad], core[1:][bad])
        else:
            raise NoPath(f"no exactly clear path from start {plain(s0)} to goal {plain(g0)}")
        path = np.vstack([s0[None], core, g0[None]])
        keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)]
        return path[keep]

    def _drop_segments(self, a: np.ndarray, b: np.ndarray) -> None:
        ia = np.atleast_1d(self._tree.query(a)[1]).tolist()
        ib = np.atleast_1d(self._tree.query(b)[1]).tolist()
        bad = {tuple(sorted(e)) for e in zip(ia, ib, strict=True)}
        keep = np.array([tuple(e) not in bad for e in self.edges.tolist()], dtype=bool)
        logger.warning("%s graph: %d edge(s) refused by the exact engine were removed",
                       self.name, int((~keep).sum()))
        self.edges = self.edges[keep]
        self._adj = self._coo = None
        self.stats["edges_removed"] = self.stats.get("edges_removed", 0) + int((~keep).sum())

    def _graph_path(self, s: np.ndarray, g: np.ndarray) -> np.ndarray:
        si, sd = self.visible_nodes(s)
        gi, gd = self.visible_nodes(g)
        if len(si) == 0:
            raise NoPath(f"start {plain(s)} sees no node of the {self.name} graph")
        if len(gi) == 0:
            raise NoPath(f"goal {plain(g)} sees no node of the {self.name} graph")
        if self.search == "astar":
            ids = astar_search(self._adjacency(), self.nodes, si, sd, gi, gd)
        else:
            ids = self._dijkstra(si, sd, gi, gd)
        if ids is None:
            raise NoPath(f"the {self.name} graph does not join start {plain(s)} to goal {plain(g)}")
        return np.vstack([s[None], self.nodes[ids], g[None]])

    def _dijkstra(self, si, sd, gi, gd) -> list[int] | None:
        # A virtual source node (index N) joined to the visible nodes by their distances.
        n = len(self.nodes)
        if self._coo is None:
            self._coo = self._adjacency().tocoo()
        adj = self._coo
        w = np.maximum(sd, 1e-12)
        aug = coo_matrix(
            (np.r_[adj.data, w], (np.r_[adj.row, np.full(len(si), n)], np.r_[adj.col, si])),
            shape=(n + 1, n + 1)).tocsr()
        dist, pred = dijkstra(aug, directed=True, indices=n, return_predecessors=True)
        total = dist[gi] + gd
        best = int(np.argmin(total))
        if not np.isfinite(total[best]):
            return None
        ids = [int(gi[best])]
        while pred[ids[-1]] >= 0 and pred[ids[-1]] != n:
            ids.append(int(pred[ids[-1]]))
        return ids[::-1]

    def shortcut(self, path, passes: int = 8) -> np.ndarray:
        """Line-of-sight shortcutting, corner cutting, then string pulling. ``(K, 2)`` ->
        ``(K', 2)``, same ends; every segment stays in line of sight (exact engine), and the
        length never grows.

        First, greedily, from each kept point jump to the farthest later point in view. Then,
        ``passes`` times, cut every corner: a vertex is replaced by two points on its two
        segments, as far from it (up to half of each segment) as the two see each other, and
        the greedy jumps run again; a path led round a post through a room's hub thus slides
        onto the post. Last, ``passes`` times, pull every inner point towards the middle of
        its two neighbours as far as both of its segments stay in line of sight.
        """
        path = np.asarray(path, dtype=float)
        if len(path) <= 2:
            return path
        pts = self._skip(path)
        shares = np.array([0.5, 0.25, 0.125, 0.0625])  # of each segment, largest first
        for _ in range(passes if len(pts) > 2 else 0):
            inner = pts[1:-1]
            before, after = pts[:-2] - inner, pts[2:] - inner
            p = inner[:, None, :] + shares[None, :, None] * before[:, None, :]
            q = inner[:, None, :] + shares[None, :, None] * after[:, None, :]
            ok = self.cspace.line_of_sight(p.reshape(-1, 2), q.reshape(-1, 2)).reshape(
                len(inner), len(shares))
            cut = ok.any(axis=1)
            if not cut.any():
                break
            pick = ok.argmax(axis=1)
            rows = [pts[:1]]
            for k in range(len(inner)):
                rows.append(np.stack([p[k, pick[k]], q[k, pick[k]]]) if cut[k] else inner[k:k + 1])
            rows.append(pts[-1:])
            pts = self._skip(np.vstack(rows))
            if len(pts) <= 2:
                return pts
        t = np.linspace(1.0, 0.0, 9)[:-1]  # candidate shares of the move, largest first
        for _ in range(passes if len(pts) > 2 else 0):
            # Odd then even inner points: each half moves with its neighbours held still, so
            # all of its candidates are checked in one vectorised call per side.
            for first in (1, 2):
                ks = np.arange(first, len(pts) - 1, 2)
                if not len(ks):
                    continue
                target = (pts[ks - 1] + pts[ks + 1]) / 2.0
                cand = pts[ks, None, :] + t[None, :, None] * (target - pts[ks])[:, None, :]
                prev = np.broadcast_to(pts[ks - 1, None, :], cand.shape).reshape(-1, 2)
                nxt = np.broadcast_to(pts[ks + 1, None, :], cand.shape).reshape(-1, 2)
                flat = cand.reshape(-1, 2)
                ok = (self.cspace.line_of_sight(prev, flat)
                      & self.cspace.line_of_sight(flat, nxt)).reshape(len(ks), len(t))
                moved = ok.any(axis=1)
                pts[ks[moved]] = cand[moved, ok[moved].argmax(axis=1)]
        return pts

    def _skip(self, path: np.ndarray, window: int = 32) -> np.ndarray:
        """Greedy line-of-sight skipping: from each kept point to the farthest later point in
        view among the next ``window`` (the window doubles while its last point is in view)."""
        out = [0]
        i, n = 0, len(path)
        while i < n - 1:
            w = window
            while True:
                later = np.arange(i + 2, min(i + 2 + w, n))
                ok = self.cspace.line_of_sight(np.broadcast_to(path[i], (len(later), 2)),
                                               path[later]) if len(later) else np.zeros(0, bool)
                if len(later) and ok[-1] and later[-1] < n - 1:
                    w *= 2
                    continue
                break
            i = int(later[np.nonzero(ok)[0][-1]]) if ok.any() else i + 1
            out.append(i)
        return path[out].copy()

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        """A JSON-ready dict (the layout and C-space parameters included)."""
        cs = self.cspace
        return {
            "format": "labyrinth-waypoint-graph/2", "name": self.name,
            "nodes": self.nodes.tolist(), "edges": self.edges.tolist(), "kinds": self.kinds,
            "stats": self.stats, "regions": [r.tolist() for r in self.regions],
            "fovea": self.fovea, "search": self.search,
            "cspace": {"clearance": cs.clearance, "hole_clearance": cs.hole_clearance,
                       "res": cs.res, "maze_name": cs.maze.name,
                       **({"board": cs.maze.to_yaml()} if cs.maze.is_board
                          else {"maze": cs.maze.to_ascii()})},
        }

    def save(self, path: str | Path) -> Path:
        """Write the graph as JSON."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict()), encoding="utf-8")
        return path

    @classmethod
    def from_dict(cls, d: dict, source: str = "<dict>") -> WaypointGraph:
        try:
            c = d["cspace"]
            name = c.get("maze_name", "maze")
            if "board" in c:
                maze = Maze.from_yaml(c["board"], source=source, name=name)
            else:
                maze = Maze.from_ascii(c["maze"], name=name, source=source)
            cspace = CSpace(maze, c["clearance"], c.get("hole_clearance"), c.get("res"))
            if d.get("course_nodes") is not None:  # a course graph keeps its own queries
                course_graph = GRAPH_KINDS["course"]  # registered by planners.course
                return course_graph.from_parts(cspace, d)
            return cls(cspace, d["nodes"], d["edges"], d["kinds"], d["name"], d["stats"],
                       d["regions"], d["fovea"], d["search"])
        except KeyError as exc:
            raise ValueError(f"{source}: not a waypoint graph (missing key {exc})") from None

    @classmethod
    def load(cls, path: str | Path) -> WaypointGraph:
        """Read a graph written by :meth:`save`."""
        path = Path(path)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: unreadable graph file ({exc})") from None
        return cls.from_dict(d, source=str(path))
