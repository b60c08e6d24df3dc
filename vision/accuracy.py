"""How good a seen map is: wall edges, holes and plans measured against the true board.

- :func:`edge_errors`: the distance of every point of the true walls' outline to the seen
  walls' outline and back (the outline of the union of the rectangles inside the playing area;
  the board's own edge is no wall edge), sampled every 0.1 mm; its maximum is the Hausdorff
  distance of the two outlines, so a lost or a phantom wall shows as a large error, not a small
  one averaged away.
- :func:`hole_errors`: each true hole matched to the nearest seen one: centre and radius errors.
- :func:`plan_validity`: plans made on the seen map with extra clearance, checked on the true
  board with the exact engine of :mod:`maze.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from maze.geometry import STEEL_BALL_RADIUS
from maze.layout import Maze

STEP = 1e-4  # m: spacing of the outline's sample points


def _union(boxes: np.ndarray, area):
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    if not len(boxes):
        return shapely.Polygon()
    return shapely.union_all(shapely.box(*boxes.T)).intersection(area)


def _outline_points(shape, inner, step: float) -> np.ndarray:
    """Points every ``step`` along the outline of ``shape`` that lie inside ``inner``."""
    line = shape.boundary.intersection(inner)
    pts = [shapely.line_interpolate_point(g, np.linspace(0.0, g.length,
                                                         max(2, int(g.length / step) + 1)))
           for g in shapely.get_parts(line) if g.length > 0]
    return np.concatenate(pts) if pts else np.zeros(0, dtype=object)


@dataclass(frozen=True)
class EdgeErrors:
    """Wall-edge errors of a seen map, metres.

    Attributes:
        true_to_seen: ``(N,)`` distance from each sample of the true outline to the seen one.
        signed: ``(N,)`` the same, positive where the seen wall reaches beyond the true edge
            (into free space: a passage seen narrower), negative where it falls short.
        seen_to_true: ``(M,)`` distance from each sample of the seen outline to the true one.
        points: ``(N, 2)`` the true outline's samples, metres.
    """

    true_to_seen: np.ndarray
    signed: np.ndarray
    seen_to_true: np.ndarray
    points: np.ndarray = field(repr=False)

    @property
    def mean(self) -> float:
        """Mean distance over the true outline, m."""
        return float(self.true_to_seen.mean()) if len(self.true_to_seen) else 0.0

    @property
    def worst(self) -> float:
        """The largest distance either way (the outlines' Hausdorff distance), m."""
        parts = [a.max() for a in (self.true_to_seen, self.seen_to_true) if len(a)]
        return float(max(parts)) if parts else 0.0

    @property
    def where(self) -> np.ndarray:
        """``(2,)`` the true outline's sample with the largest error, m."""
        if not len(self.true_to_seen):
            return np.full(2, np.nan)
        return self.points[int(np.argmax(self.true_to_seen))]


def edge_errors(true: Maze, seen: Maze, step: float = STEP) -> EdgeErrors:
    """The seen walls' outline against the true one (module docstring).

    Args:
        true: the true board.
        seen: the map seen of it (same playing area).
        step: spacing of the samples along the outlines, m.
    """
    hw, hh = true.geometry.size[0] / 2, true.geometry.size[1] / 2
    area = shapely.box(-hw, -hh, hw, hh)
    eps = 1e-6
    inner = shapely.box(-hw + eps, -hh + eps, hw - eps, hh - eps)
    t, s = _union(true.geometry.walls, area), _union(seen.geometry.walls, area)
    tp, sp = _outline_points(t, inner, step), _outline_points(s, inner, step)
    d_ts = np.asarray(shapely.distance(s.boundary, tp), float) if len(tp) else np.zeros(0)
    d_st = np.asarray(shapely.distance(t.boundary, sp), float) if len(sp) else np.zeros(0)
    sign = np.where(shapely.covers(s, tp), 1.0, -1.0) if len(tp) else np.zeros(0)
    # A sample on the seen outline itself is covered: error zero either way.
    xy = shapely.get_coordinates(tp) if len(tp) else np.zeros((0, 2))
    return EdgeErrors(d_ts, sign * d_ts, d_st, xy)


@dataclass(frozen=True)
class HoleErrors:
    """Per true hole: the nearest seen hole's errors, metres.

    Attributes:
        true: ``(N, 3)`` the true holes ``(x, y, r)``.
        centre: ``(N,)`` centre distance to the matched seen hole (inf when none was seen).
        radius: ``(N,)`` seen radius minus true radius (nan when none was seen).
        phantoms: seen holes more than 3 mm from every true one.
    """

    true: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    phantoms: int


def hole_errors(true: Maze, seen: Maze, reach: float = 3e-3) -> HoleErrors:
    """Each true round hole against the nearest seen one (within ``reach`` metres)."""
    t = np.asarray(true.geometry.holes, float).reshape(-1, 3)
    s = np.asarray(seen.geometry.holes, float).reshape(-1, 3)
    centre = np.full(len(t), np.inf)
    radius = np.full(len(t), np.nan)
    phantoms = len(s)
    if len(t) and len(s):
        d = np.linalg.norm(t[:, None, :2] - s[None, :, :2], axis=2)
        j = d.argmin(axis=1)
        hit = d[np.arange(len(t)), j] <= reach
        centre[hit] = d[np.arange(len(t)), j][hit]
        radius[hit] = s[j[hit], 2] - t[hit, 2]
        phantoms = int((d.min(axis=0) > reach).sum())
    return HoleErrors(t, centre, radius, phantoms)


@dataclass
class Validity:
    """Plans on a seen map checked on the true board.

    Attributes:
        pairs: start-goal pairs asked (each one the true map's planner joins validly at the
            same clearances).
        valid: plans of the seen map clear of the true walls by the ball's radius, the centre
            off every true hole.
        invalid: plans of the seen map that touch a true wall or cross a true hole.
        no_path: pairs the seen map's planner could not join (a passage seen closed, or an
            end seen inside a wall).
        through_passages: pairs chosen on either side of a narrow passage of the course.
    """

    pairs: int = 0
    valid: int = 0
    invalid: int = 0
    no_path: int = 0
    through_passages: int = 0

    @property
    def share(self) -> float:
        """Valid plans per pair asked."""
        return self.valid / self.pairs if self.pairs else float("nan")


def _passage_pairs(true: Maze, rng: np.random.Generator, clearance: float,
                   hole_clearance: float, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Up to ``n`` pairs on the course, 1-3 cm before and after its narrow passages (at most
    1 mm wider than the ball), each moved to the nearest point where the ball fits."""
    from maze import suite

    course = true.course
    if course is None:
        return []
    hi = 2 * STEEL_BALL_RADIUS + 1e-3
    found = suite.passages(true.geometry, course, 2 * STEEL_BALL_RADIUS, hi)
    if not found:
        return []
    s, xy, _ = suite.widths_along(true.geometry, course)
    out = []
    for k in range(n):
        p = found[k % len(found)]
        a = np.interp(p.start - rng.uniform(0.01, 0.03), s, np.arange(len(s)))
        b = np.interp(p.end + rng.uniform(0.01, 0.03), s, np.arange(len(s)))
        ends = [true.geometry.nearest_fit(xy[int(np.clip(round(i), 0, len(s) - 1))],
                                          clearance, hole_clearance) for i in (a, b)]
        if all(e is not None for e in ends):
            out.append((ends[0], ends[1]))
    return out


def plan_validity(true: Maze, seen: Maze, rng: np.random.Generator, pairs: int = 50,
                  extra: float = 2e-4, radius: float = STEEL_BALL_RADIUS,
                  planner: str = "convex", passage_share: float = 0.3) -> Validity:
    """Plans on ``seen`` with ``extra`` clearance beyond the physical rule, checked on ``true``.

    Both maps are planned with ``clearance = radius + extra`` from walls and ``extra`` outside
    holes. Pairs are drawn on the true board (uniformly over its free area at those
    clearances, and a ``passage_share`` of them on either side of the course's narrow
    passages) and kept when the true map's own plan joins them and holds; the seen map's plan
    must then hold on the true board by the physical rule (``radius`` from every wall and the
    frame, the centre off every hole): ``extra`` is what the map's errors may use up.

    Args:
        true: the true board.
        seen: the map seen of it.
        rng: the pairs' generator.
        pairs: pairs to ask.
        extra: clearance added on the seen map (and the true one), m.
        radius: the ball's radius, m.
        planner: the planner's name (:func:`planners.build`).
        passage_share: share of the pairs drawn across narrow passages (boards with a course).
    """
    import planners

    c, hc = radius + extra, extra
    g_true = planners.build(planner, true, clearance=c, hole_clearance=hc, seed=0)
    g_seen = planners.build(planner, seen, clearance=c, hole_clearance=hc, seed=0)
    geo = true.geometry
    out = Validity()

    def holds(path: np.ndarray) -> bool:
        return bool(geo.segment_clear(path[:-1], path[1:], radius, 0.0).all())

    def ask(a: np.ndarray, b: np.ndarray, across: bool) -> None:
        try:
            if not holds(g_true.plan(a, b)):
                return
        except planners.NoPath:
            return
        out.pairs += 1
        out.through_passages += across
        try:
            path = g_seen.plan(a, b)
        except (planners.NoPath, ValueError):  # or an end the seen map has inside a wall
            out.no_path += 1
            return
        if holds(path):
            out.valid += 1
        else:
            out.invalid += 1

    for a, b in _passage_pairs(true, rng, c, hc, int(round(passage_share * pairs))):
        ask(a, b, True)
    regions = geo.regions(c, hc)
    weights = np.array([r.area for r in regions])
    for _ in range(40 * pairs):
        if out.pairs >= pairs or not len(regions):
            break
        region = regions[int(rng.choice(len(regions), p=weights / weights.sum()))]
        a, b = geo.sample_in(rng, region, c, hc, n=2)
        ask(a, b, False)
    return out
