"""The ``course`` planner: a layout's own course (the route a person would draw) as the plan.

A metric board may carry a course (``Maze.from_geometry(course=...)``, a board file's
``course``): ordered waypoints from start to goal. This planner makes it a chain graph
(:class:`CourseGraph`) after checking every waypoint and segment against the C-space with the
exact engine, and its plans pass **every course waypoint in order**: none is skipped or cut
short, whatever ``shortcut`` says.

- :func:`check_course` names every waypoint and segment that breaks a clearance: its index,
  which clearance (``clearance`` from walls and the frame, ``hole_clearance`` outside the holes),
  by how much, and the obstacle (``walls[7]``, ``the frame``, ``holes[3]``).
- A plan never breaks the clearances: a waypoint that does not keep them is moved to the nearest
  point that does, and a segment that breaks them is replaced by the shortest way round through
  a ``convex`` graph of the same C-space (``repair=True``, the default) or the course is refused
  (``strict=True``). Each repair is logged as a warning and kept in ``stats["repairs"]``: the
  segment, the obstacles it broke, and the polyline that replaces it (so that a run can print
  and draw it).
- A query joins the course where the ball is: a start within ``join`` metres of the course (in
  sight of it) joins at the next waypoint after its nearest point on the course (at the first
  waypoint when that point lies on the first segment); a start off the course joins at the first
  waypoint. The goal is joined from the last waypoint only. A leg that has no straight line of
  sight goes round through the ``convex`` graph; a start or goal that cannot join is named in a
  :class:`planners.NoPath`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from maze.measure import segment_clearances
from maze.numbers import plain
from planners.cspace import CSpace
from planners.graph import GRAPH_KINDS, NoPath, WaypointGraph

logger = logging.getLogger(__name__)

TOLERANCE = 1e-8  # m: violations smaller than this are rounding, not a break
JOIN = 0.02  # m: a start this close to the course (and in sight of it) is on the course


@dataclass(frozen=True)
class CourseViolation:
    """A course segment (``index``: from waypoint ``index`` to ``index + 1``) or waypoint
    (``segment`` False) that comes ``by`` metres inside ``which`` clearance of ``obstacle``."""

    index: int
    which: str  # "clearance" (walls and frame) or "hole_clearance"
    by: float
    kept: float
    segment: bool = True
    obstacle: str = ""

    def __str__(self) -> str:
        what = f"segment {self.index} ({self.index} -> {self.index + 1})" if self.segment \
            else f"waypoint {self.index}"
        where = "walls and the frame" if self.which == "clearance" else "holes' edges"
        near = f" of {self.obstacle}" if self.obstacle else ""
        return (f"{what} comes {self.by * 1000:.3f} mm inside the {self.which}{near} (keeps "
                f"{self.kept * 1000:.3f} mm from the {where})")

    def to_dict(self) -> dict:
        return {"index": self.index, "which": self.which, "by_m": self.by, "kept_m": self.kept,
                "segment": self.segment, "obstacle": self.obstacle}


def _obstacle(geometry, wall_index: int, hole_index: int, which: str) -> str:
    if which == "clearance":
        return f"walls[{wall_index}]" if wall_index >= 0 else "the frame"
    n = len(geometry.holes)
    return f"holes[{hole_index}]" if hole_index < n else f"square hole {hole_index - n}"


def check_course(cspace: CSpace, course=None) -> list[CourseViolation]:
    """Every waypoint and segment of ``course`` that breaks a clearance of ``cspace``, with the
    obstacle it comes too close to (waypoints first, then segments, each in course order).

    Args:
        cspace: the C-space (its clearances and exact geometry).
        course: ``(M, 2)`` waypoints, metres; None for the layout's own course.

    Raises:
        ValueError: the layout has no course and none is given.
    """
    c = _course_of(cspace, course)
    g = cspace.geometry
    out = []
    for items, segment in (((c, c), False), ((c[:-1], c[1:]), True)):
        wall, hole, wi, hi = segment_clearances(g, *items)
        for i, (w, h) in enumerate(zip(wall, hole, strict=True)):
            for which, kept, need in (("clearance", w, cspace.clearance),
                                      ("hole_clearance", h, cspace.hole_clearance)):
                if kept < need - TOLERANCE:
                    out.append(CourseViolation(i, which, need - float(kept), float(kept), segment,
                                               _obstacle(g, int(wi[i]), int(hi[i]), which)))
    return out


def _convex(cspace: CSpace, rng: np.random.Generator) -> WaypointGraph:
    """The ``convex`` graph of ``cspace`` (repairs and far legs go round through it)."""
    from planners.regions import build_regions

    return build_regions(cspace, rng, "rectangle", "convex")


def _course_of(cspace: CSpace, course) -> np.ndarray:
    if course is None:
        course = cspace.maze.course
    if course is None:
        raise ValueError(f"layout {cspace.maze.name!r} has no course: the course planner needs "
                         f"a layout that carries one (Maze.from_geometry(course=...) or a "
                         f"board file's course field)")
    c = np.asarray(course, dtype=float).reshape(-1, 2)
    if len(c) < 2:
        raise ValueError(f"a course needs at least 2 waypoints, got {len(c)}")
    return c


class CourseGraph(WaypointGraph):
    """A layout's course as a chain: node ``course_nodes[k]`` is course waypoint ``k`` (moved
    to the nearest point that keeps the clearances where it does not), repaired segments add
    the nodes of their way round between.

    :meth:`plan` returns the chain itself from where the start joins it to its end, then the
    goal: every course waypoint after the joining point, in order (see the module's text).

    Args:
        cspace, nodes, edges, kinds, name, stats: as :class:`planners.WaypointGraph`.
        course_nodes: ``(M,)`` node index of each course waypoint (increasing).
        join: metres within which a start is on the course (:data:`JOIN`).
        rng: seeds the ``convex`` graph of the legs that have no straight line of sight.
        helper: that graph, if built already.
    """

    def __init__(self, cspace: CSpace, nodes, edges, kinds, name: str = "course",
                 stats: dict | None = None, course_nodes=None, join: float = JOIN,
                 rng: np.random.Generator | None = None, helper: WaypointGraph | None = None
                 ) -> None:
        super().__init__(cspace, nodes, edges, kinds, name, stats=stats)
        n = len(self.nodes)
        self.course_nodes = (np.arange(n) if course_nodes is None
                             else np.asarray(course_nodes, dtype=np.int64).reshape(-1))
        if len(self.course_nodes) < 2 or self.course_nodes[0] != 0 or \
                self.course_nodes[-1] != n - 1 or (np.diff(self.course_nodes) <= 0).any():
            raise ValueError(f"course_nodes must rise from 0 to {n - 1}, got "
                             f"{self.course_nodes.tolist()}")
        self.join = float(join)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._helper = helper

    def helper(self) -> WaypointGraph:
        """The ``convex`` graph of the same C-space that legs and repairs go round through
        (built on first use)."""
        if self._helper is None:
            self._helper = _convex(self.cspace, self._rng)
        return self._helper

    def entry(self, xy) -> int:
        """The node where a start at ``xy`` ``(2,)`` joins the chain: the next node after its
        nearest point on the chain if that point is within :attr:`join` and in sight (node 0
        when it lies on the first segment), else node 0."""
        p = np.asarray(xy, dtype=float).reshape(2)
        a, b = self.nodes[:-1], self.nodes[1:]
        ab = b - a
        l2 = np.maximum((ab ** 2).sum(axis=1), 1e-30)
        t = np.clip(((p - a) * ab).sum(axis=1) / l2, 0.0, 1.0)
        q = a + t[:, None] * ab
        d = np.hypot(*(q - p).T)
        near = np.flatnonzero(d <= self.join)
        if len(near):
            near = near[self.cspace.line_of_sight(np.broadcast_to(p, (len(near), 2)), q[near])]
        if not len(near):
            return 0
        k = int(near[np.argmin(d[near])])
        return 0 if k == 0 else k + 1

    def _leg(self, a: np.ndarray, b: np.ndarray, what: str) -> np.ndarray:
        """``(K, 2)`` from ``a`` to ``b``: straight when in sight, else round through the
        helper graph (shortcut).

        Raises:
            NoPath: naming ``what``.
        """
        if self.cspace.line_of_sight(a, b):
            return np.stack([a, b])
        try:
            return self.helper().plan(a, b, shortcut=True)
        except NoPath as exc:
            raise NoPath(f"the {what} cannot join the course of {self.cspace.maze.name!r}: "
                         f"{exc}") from None

    def plan(self, start_xy, goal_xy, shortcut: bool = False) -> np.ndarray:
        """The course from where the start joins it to its last waypoint, then the goal.

        Every course waypoint after the joining point is passed, in order; ``shortcut`` never
        drops one (it is accepted for the common interface: only the legs that go round
        through the helper graph are pulled tight). Every segment keeps both clearances exactly,
        as :meth:`planners.WaypointGraph.plan` says.

        Args:
            start_xy: ``(2,)`` world start, metres.
            goal_xy: ``(2,)`` world goal, metres.
            shortcut: ignored for the course's own waypoints.

        Returns:
            ``(K, 2)`` world points, ``start_xy`` first and ``goal_xy`` last.

        Raises:
            ValueError: start or goal outside the board or inside a wall or a hole.
            NoPath: the start or the goal cannot join the course (naming which).
        """
        del shortcut
        s0 = self.check_point(start_xy, "start")
        g0 = self.check_point(goal_xy, "goal")
        s, g = self._snap(s0, "start"), self._snap(g0, "goal")
        first, last = self.nodes[0], self.nodes[-1]
        ls, lg, lc = self.cspace.component(np.stack([s, g, first]))
        for what, p, label in (("start", s0, ls), ("goal", g0, lg)):
            if label == 0 or label != lc:
                raise NoPath(f"the {what} {plain(p)} cannot join the course of "
                             f"{self.cspace.maze.name!r}: it lies in another free region than "
                             f"the course's waypoints")
        k = self.entry(s)
        head = self._leg(s, self.nodes[k], "start")
        tail = self._leg(last, g, "goal")
        path = np.vstack([s0[None], head, self.nodes[k + 1:-1], tail, g0[None]])
        keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)]
        path = path[keep]
        inner = path[1:-1] if len(path) > 2 else path
        bad = ~self.cspace.line_of_sight(inner[:-1], inner[1:])
        if bad.any():  # not expected: every piece is checked or clear by construction
            i = int(np.flatnonzero(bad)[0])
            raise NoPath(f"the course plan of {self.cspace.maze.name!r} breaks a clearance "
                         f"between {plain(inner[i])} and {plain(inner[i + 1])}")
        return path

    def to_dict(self) -> dict:
        return {**super().to_dict(), "course_nodes": self.course_nodes.tolist(),
                "join": self.join}

    @classmethod
    def from_parts(cls, cspace: CSpace, d: dict) -> CourseGraph:
        """The graph of its saved form ``d`` (:meth:`WaypointGraph.to_dict`) on ``cspace``."""
        return cls(cspace, d["nodes"], d["edges"], d["kinds"], d["name"], d["stats"],
                   d["course_nodes"], d.get("join", JOIN))


def build_course(cspace: CSpace, rng: np.random.Generator, repair: bool = True,
                 strict: bool = False, join: float = JOIN) -> CourseGraph:
    """The layout's course as a chain graph (:class:`CourseGraph`).

    Args:
        cspace: the C-space.
        rng: seeds the ``convex`` graph that repairs broken segments and joins far legs.
        repair: replace a segment that breaks a clearance by the shortest way round (else the
            course is refused, naming the segment: a plan must never go through it).
        strict: refuse a course with any violation (ValueError naming every one).
        join: metres within which a start is on the course.

    Raises:
        ValueError: the layout has no course, or ``strict`` (or not ``repair``) and the course
            breaks a clearance (naming every segment and obstacle).
        NoPath: a broken segment cannot be repaired (its ends lie in different free regions).
    """
    c = _course_of(cspace, None)
    name = cspace.maze.name
    found = check_course(cspace, c)
    if found and (strict or not repair):
        raise ValueError(f"the course of {name!r} breaks its clearances (the ball keeps "
                         f"{cspace.clearance * 1000:.3f} mm from walls and "
                         f"{cspace.hole_clearance * 1000:.3f} mm from holes): "
                         + "; ".join(str(v) for v in found))
    pts = c.copy()
    moved = []
    for i in np.flatnonzero(~cspace.is_free(pts)):
        pts[i] = cspace.nearest_free(pts[i])
        moved.append(int(i))
        why = "; ".join(str(v) for v in found if not v.segment and v.index == i)
        logger.warning("course of %r: waypoint %d %s is moved to %s, the nearest point that "
                       "keeps the clearances (%s)", name, i, plain(c[i]), plain(pts[i]), why)
    ok = cspace.line_of_sight(pts[:-1], pts[1:])
    helper = None
    nodes, course_nodes, repairs = [pts[0]], [0], []
    for i in range(len(pts) - 1):
        if not ok[i]:
            why = [v for v in found if v.segment and v.index == i]
            if helper is None:
                helper = _convex(cspace, rng)
            try:
                way = helper.plan(pts[i], pts[i + 1], shortcut=True)
            except NoPath as exc:
                raise NoPath(f"course segment {i} ({i} -> {i + 1}) of {name!r} breaks a "
                             f"clearance ({'; '.join(str(v) for v in why) or 'moved ends'}) "
                             f"and cannot be repaired: {exc}") from None
            nodes += list(way[1:-1])
            length = float(np.hypot(*np.diff(way, axis=0).T).sum())
            repairs.append({"segment": i, "from": pts[i].tolist(), "to": pts[i + 1].tolist(),
                            "polyline": way.tolist(), "length_m": length,
                            "straight_m": float(np.hypot(*(pts[i + 1] - pts[i]))),
                            "obstacles": sorted({v.obstacle for v in why}),
                            "violations": [v.to_dict() for v in why]})
            logger.warning("course of %r: segment %d (%d -> %d) %s; the plan goes round it "
                           "through %d points (%.3f m instead of %.3f m)", name, i, i, i + 1,
                           "; ".join(str(v) for v in why) or "joins moved waypoints",
                           len(way) - 2, length, repairs[-1]["straight_m"])
        nodes.append(pts[i + 1])
        course_nodes.append(len(nodes) - 1)
    nodes = np.array(nodes)
    edges = np.stack([np.arange(len(nodes) - 1), np.arange(1, len(nodes))], axis=1)
    stats = {"violations": [v.to_dict() for v in found], "course_points": int(len(c)),
             "moved_points": moved, "repaired_segments": len(repairs), "repairs": repairs,
             "edges_checked": True}
    return CourseGraph(cspace, nodes, edges, ["course"] * len(nodes), "course", stats=stats,
                       course_nodes=course_nodes, join=join, rng=rng, helper=helper)


GRAPH_KINDS["course"] = CourseGraph
