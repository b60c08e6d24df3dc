"""The ``course`` planner: a layout's own course (the route a person would draw) as the plan.

A metric board may carry a course (``Maze.from_geometry(course=...)``, a board file's
``course``): ordered waypoints from start to goal. This planner makes it a graph, a chain of the
course's points, after checking every point and segment against the C-space with the exact
engine. :func:`check_course` names every segment that breaks a clearance: its index, which
clearance (``clearance`` from walls and the frame, ``hole_clearance`` outside the holes) and by
how much. A plan never breaks the clearances: a point that does not keep them is moved to the
nearest point that does, and a segment that breaks them is replaced by the shortest way round
through a ``convex`` graph of the same C-space (``repair=True``, the default; the violations
stay listed in ``stats["violations"]``), or the planner refuses the course (``strict=True``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maze.layout import Maze
from planners.cspace import CSpace
from planners.graph import NoPath, WaypointGraph

TOLERANCE = 1e-8  # m: violations smaller than this are rounding, not a break


@dataclass(frozen=True)
class CourseViolation:
    """A course segment (``index``: from waypoint ``index`` to ``index + 1``) or waypoint
    (``segment`` False) that comes ``by`` metres inside ``which`` clearance."""

    index: int
    which: str  # "clearance" (walls and frame) or "hole_clearance"
    by: float
    kept: float
    segment: bool = True

    def __str__(self) -> str:
        what = f"segment {self.index} ({self.index} -> {self.index + 1})" if self.segment \
            else f"waypoint {self.index}"
        where = "walls and the frame" if self.which == "clearance" else "holes' edges"
        return (f"{what} comes {self.by * 1000:.3f} mm inside the {self.which} (keeps "
                f"{self.kept * 1000:.3f} mm from the {where})")

    def to_dict(self) -> dict:
        return {"index": self.index, "which": self.which, "by_m": self.by, "kept_m": self.kept,
                "segment": self.segment}


def check_course(cspace: CSpace | Maze, course=None) -> list[CourseViolation]:
    """Every segment (and lone waypoint) of ``course`` that breaks a clearance of ``cspace``.

    Args:
        cspace: the C-space (its clearances and exact geometry), or a maze: then its C-space at
            the layout's default clearances (:meth:`maze.Maze.clearances`).
        course: ``(M, 2)`` waypoints, metres; None for the layout's own course.

    Raises:
        ValueError: the layout has no course and none is given.
        TypeError: ``cspace`` is neither a C-space nor a maze.
    """
    if isinstance(cspace, Maze):
        cspace = CSpace(cspace)
    elif not isinstance(cspace, CSpace):
        raise TypeError(f"check_course needs a planners.CSpace or a maze.Maze, got "
                        f"{type(cspace).__name__}")
    c = _course_of(cspace, course)
    wall, hole = cspace.clearances_of(c[:-1], c[1:])
    out = []
    for i, (w, h) in enumerate(zip(wall, hole, strict=True)):
        if w < cspace.clearance - TOLERANCE:
            out.append(CourseViolation(i, "clearance", cspace.clearance - float(w), float(w)))
        if h < cspace.hole_clearance - TOLERANCE:
            out.append(CourseViolation(i, "hole_clearance", cspace.hole_clearance - float(h),
                                       float(h)))
    return out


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


def build_course(cspace: CSpace, rng: np.random.Generator, repair: bool = True,
                 strict: bool = False) -> WaypointGraph:
    """The layout's course as a chain graph.

    Args:
        cspace: the C-space.
        rng: seeds the ``convex`` graph that repairs broken segments.
        repair: replace a segment that breaks a clearance by the shortest way round (else it is
            left out, and plans through it raise :class:`planners.NoPath`).
        strict: refuse a course with any violation (ValueError naming every one).

    Raises:
        ValueError: the layout has no course, or ``strict`` and the course breaks a clearance.
        NoPath: a broken segment cannot be repaired (its ends lie in different free regions).
    """
    c = _course_of(cspace, None)
    found = check_course(cspace, c)
    if strict and found:
        raise ValueError(f"the course of {cspace.maze.name!r} breaks its clearances: "
                         + "; ".join(str(v) for v in found))
    pts = c.copy()
    moved = []
    for i in np.flatnonzero(~cspace.is_free(pts)):
        pts[i] = cspace.nearest_free(pts[i])
        moved.append(int(i))
    ok = cspace.line_of_sight(pts[:-1], pts[1:])
    nodes = [pts[0]]
    edges = []
    helper = None
    for i in range(len(pts) - 1):
        if ok[i]:
            nodes.append(pts[i + 1])
            edges.append((len(nodes) - 2, len(nodes) - 1))
            continue
        if not repair:
            nodes.append(pts[i + 1])
            continue
        if helper is None:
            from planners.regions import build_regions

            helper = build_regions(cspace, rng, "rectangle", "convex")
        try:
            way = helper.plan(pts[i], pts[i + 1], shortcut=True)
        except NoPath as exc:
            raise NoPath(f"course segment {i} of {cspace.maze.name!r} breaks a clearance and "
                         f"cannot be repaired: {exc}") from None
        for p in way[1:]:
            nodes.append(p)
            edges.append((len(nodes) - 2, len(nodes) - 1))
    nodes = np.array(nodes)
    stats = {"violations": [v.to_dict() for v in found], "course_points": int(len(c)),
             "moved_points": moved, "repaired_segments": int((~ok).sum()) if repair else 0,
             "edges_checked": False}
    return WaypointGraph(cspace, nodes, np.array(edges, dtype=int).reshape(-1, 2),
                         ["course"] * len(nodes), "course", stats=stats)
