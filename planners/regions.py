"""Convex-region planners: one decomposition loop, pluggable region growers.

Reference, section 4.1.3 (algorithm 2) and 4.1.4. From a seed, a region of free space is grown
until it cannot grow while staying convex; every run of free pixels just outside the region is
a *gateway*; from every gateway whose far side belongs to no region yet the next region is grown,
until every gateway has a region on both sides. Edges go centre - gateway - centre: the gateway
lies on the border of both (convex) regions, so each half edge is in line of sight.

Growers (the notion of convexity):

- ``rectangle``: an axis-aligned rectangle grown one pixel per side per round until no side can
  grow (algorithm 2).
- ``flood``: the symmetric flood fill of section 4.1.4: rings of equal steps in every
  direction, stopped before the ring that makes the region's convex hull cover a blocked pixel.
- ``los``: pixels that see the seed and the region's extreme points (mutual line of sight).

:func:`attraction_points` is algorithm 3: blurred free space, brightest 20 % of each region's
pixels, centroids of the connected blobs.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import cv2
import numpy as np

from planners.cspace import CSpace
from planners.graph import WaypointGraph

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=np.uint8)
_NEIGH4 = ((-1, 0), (1, 0), (0, -1), (0, 1))


# ---------------------------------------------------------------------- growers
def grow_rectangle(avail: np.ndarray, seed: tuple[int, int], cspace: CSpace) -> np.ndarray:
    """Largest rectangle grown around ``seed`` in equal steps; ``(M, 2)`` pixels.

    A side that cannot advance stops for good. A side also stops where a strip whose two
    lateral sides have stopped would leave its corridor (the pixels beside both ends of the
    new row are free): a door or a corridor mouth then stays one region instead of pushing a
    thin strip across the room behind it.
    """
    del cspace
    hp, wp = avail.shape
    pad = np.pad(avail, 1, constant_values=False)  # pad[r + 1, c + 1] == avail[r, c]
    r0 = r1 = seed[0]
    c0 = c1 = seed[1]
    act = [True, True, True, True]  # up, down, left, right

    def opens(side: int, k: int) -> bool:
        """Whether any of the next ``k`` rows/columns of ``side`` leaves a corridor."""
        if side < 2 and not (act[2] or act[3]):
            rows = range(r0 - k, r0) if side == 0 else range(r1 + 1, r1 + k + 1)
            rr = np.fromiter(rows, int) + 1
            return bool((pad[rr, c0] & pad[rr, c1 + 2]).any())
        if side >= 2 and not (act[0] or act[1]):
            cols = range(c0 - k, c0) if side == 2 else range(c1 + 1, c1 + k + 1)
            cc = np.fromiter(cols, int) + 1
            return bool((pad[r0, cc] & pad[r1 + 2, cc]).any())
        return False

    def fits(k: int) -> bool:
        a0, a1 = r0 - k * act[0], r1 + k * act[1]
        b0, b1 = c0 - k * act[2], c1 + k * act[3]
        return a0 >= 0 and b0 >= 0 and a1 < hp and b1 < wp and bool(
            avail[a0:a1 + 1, b0:b1 + 1].all()) and not any(
            opens(s, k) for s in range(4) if act[s])

    while any(act):
        # Galloping: the largest k for which every growing side advances k steps together
        # equals k rounds of one-pixel steps, found in O(log k) window checks.
        lo, hi = 0, 1
        while fits(hi):
            lo, hi = hi, hi * 2
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        r0, r1, c0, c1 = r0 - lo * act[0], r1 + lo * act[1], c0 - lo * act[2], c1 + lo * act[3]
        # One round of single steps: a side that cannot advance stops for good.
        for side in range(4):
            if not act[side]:
                continue
            if side == 0:
                ok = r0 > 0 and avail[r0 - 1, c0:c1 + 1].all() and not opens(0, 1)
                r0 -= int(ok)
            elif side == 1:
                ok = r1 < hp - 1 and avail[r1 + 1, c0:c1 + 1].all() and not opens(1, 1)
                r1 += int(ok)
            elif side == 2:
                ok = c0 > 0 and avail[r0:r1 + 1, c0 - 1].all() and not opens(2, 1)
                c0 -= int(ok)
            else:
                ok = c1 < wp - 1 and avail[r0:r1 + 1, c1 + 1].all() and not opens(3, 1)
                c1 += int(ok)
            act[side] = bool(ok)
    rr, cc = np.mgrid[r0:r1 + 1, c0:c1 + 1]
    return np.stack([rr.ravel(), cc.ravel()], axis=1)


def _window(pix: np.ndarray, shape, margin: int) -> tuple[int, int, int, int]:
    lo = np.maximum(pix.min(axis=0) - margin, 0)
    hi = np.minimum(pix.max(axis=0) + margin + 1, shape)
    return int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1])


def _hull_inside(mask: np.ndarray, allowed: np.ndarray) -> bool:
    pts = cv2.findNonZero(mask.astype(np.uint8))
    hull = cv2.convexHull(pts)
    fill = np.zeros(mask.shape, dtype=np.uint8)
    cv2.fillConvexPoly(fill, hull, 1)
    return not bool((fill.astype(bool) & ~allowed).any())


def grow_flood(avail: np.ndarray, seed: tuple[int, int], cspace: CSpace) -> np.ndarray:
    """Symmetric flood fill: equal 4-connected rings while the region's convex hull stays in
    the available space (reference, section 4.1.4); ``(M, 2)`` pixels.

    A ring that would break convexity is added pixel by pixel (nearest to the seed first),
    keeping those that leave the hull inside: the fill stops growing where it would start to
    wrap around a wall and goes on elsewhere, like a rectangle side that stops.
    """
    del cspace
    pix = np.array([seed])
    while True:
        a0, a1, b0, b1 = _window(pix, avail.shape, 1)
        reg = np.zeros((a1 - a0, b1 - b0), dtype=bool)
        reg[pix[:, 0] - a0, pix[:, 1] - b0] = True
        win = avail[a0:a1, b0:b1]
        ring = cv2.dilate(reg.astype(np.uint8), _CROSS).astype(bool) & win & ~reg
        if not ring.any():
            return pix
        cand = reg | ring
        if not _hull_inside(cand, win):
            cand = reg.copy()
            ring_px = np.argwhere(ring)
            d = ((ring_px + (a0, b0) - np.asarray(seed)) ** 2).sum(axis=1)
            for r, c in ring_px[np.argsort(d, kind="stable")]:
                cand[r, c] = True
                if not _hull_inside(cand, win):
                    cand[r, c] = False
            if cand.sum() == reg.sum():
                return pix
        pix = np.argwhere(cand) + (a0, b0)


def grow_los(avail: np.ndarray, seed: tuple[int, int], cspace: CSpace) -> np.ndarray:
    """Rings of pixels kept when they see the seed and the region's hull corners (mutual line of
    sight, reference section 4.1.4); ``(M, 2)`` pixels."""
    pix = np.array([seed])
    while True:
        a0, a1, b0, b1 = _window(pix, avail.shape, 1)
        reg = np.zeros((a1 - a0, b1 - b0), dtype=np.uint8)
        reg[pix[:, 0] - a0, pix[:, 1] - b0] = 1
        ring = np.argwhere(cv2.dilate(reg, _CROSS).astype(bool) & avail[a0:a1, b0:b1]
                           & ~reg.astype(bool)) + (a0, b0)
        if not len(ring):
            return pix
        if len(pix) >= 3:
            hull = cv2.convexHull(pix[:, ::-1].astype(np.int32)).reshape(-1, 2)[:, ::-1]
        else:
            hull = pix
        refs = np.vstack([[seed], hull])
        a = np.repeat(cspace.px_centre(ring), len(refs), axis=0)
        b = np.tile(cspace.px_centre(refs), (len(ring), 1))
        ok = cspace.line_of_sight(a, b).reshape(len(ring), len(refs)).all(axis=1)
        if not ok.any():
            return pix
        pix = np.vstack([pix, ring[ok]])


GROWERS: dict[str, Callable] = {"rectangle": grow_rectangle, "flood": grow_flood, "los": grow_los}


# ---------------------------------------------------------------------- decomposition
class Decomposition:
    """Regions and gateways of the free space.

    Attributes:
        owner: ``(Hp, Wp)`` int32: -1 blocked, else the region index of each free pixel.
        regions: list of ``(M, 2)`` int pixel arrays.
        centres: list of ``(2,)`` continuous raster (row, col) points.
        gateways: list of ``(point, region_a, region_b, pixel_a, pixel_b)``: the continuous
            raster point on the shared border and the pixels on either side of it.
    """

    def __init__(self, cspace: CSpace, rng: np.random.Generator, grower: str = "rectangle"):
        if grower not in GROWERS:
            raise ValueError(f"unknown region grower {grower!r}; known: {', '.join(GROWERS)}")
        self.cspace = cspace
        self.grow = GROWERS[grower]
        self.grower = grower
        self.conn = 4 if grower == "rectangle" else 8  # runs along a rectangle's sides are straight
        free = cspace.free_px
        self.owner = np.where(free, 0, -1).astype(np.int32)  # 0 = unclaimed; regions from 1
        self.regions: list[np.ndarray] = []
        self.centres: list[np.ndarray] = []
        self.gateways: list[tuple] = []
        self._pair_gates: dict[tuple[int, int], list[tuple[int, int]]] = {}
        while True:
            left = np.argwhere(self.owner == 0)
            if not len(left):
                break
            seed = tuple(int(v) for v in left[int(rng.integers(len(left)))])
            queue = deque([self._new_region(seed)])
            while queue:
                queue.extend(self._expand(queue.popleft()))
        self.owner[self.owner > 0] -= 1  # region ids from 0

    def _new_region(self, seed: tuple[int, int]) -> int:
        pix = self.grow(self.owner == 0, seed, self.cspace)
        k = len(self.regions) + 1
        self.owner[pix[:, 0], pix[:, 1]] = k
        self.regions.append(pix)
        if self.grower == "rectangle":
            centre = (pix.min(axis=0) + pix.max(axis=0) + 1) / 2.0
        elif self.grower == "los":
            centre = np.asarray(seed, dtype=float) + 0.5  # every pixel of the region sees it
        else:
            mean = pix.mean(axis=0)
            centre = pix[np.argmin(((pix - mean) ** 2).sum(axis=1))] + 0.5
        self.centres.append(centre)
        return k

    def _runs(self, k: int) -> list[tuple[int, np.ndarray]]:
        """Runs of free pixels just outside region ``k``: ``(owner, (L, 2) pixels)``."""
        pix = self.regions[k - 1]
        a0, a1, b0, b1 = _window(pix, self.owner.shape, 1)
        own = self.owner[a0:a1, b0:b1]
        reg = (own == k).astype(np.uint8)
        border = cv2.dilate(reg, _CROSS).astype(bool) & (own >= 0) & (own != k)
        runs = []
        for label in np.unique(own[border]):
            n, lab = cv2.connectedComponents((border & (own == label)).astype(np.uint8),
                                             connectivity=self.conn)
            # All runs' pixels in one pass, grouped by component (row-major order kept).
            rr, cc = np.nonzero(lab)
            ids = lab[rr, cc]
            order = np.argsort(ids, kind="stable")
            pix = np.stack([rr[order] + a0, cc[order] + b0], axis=1)
            cuts = np.searchsorted(ids[order], np.arange(2, n))
            runs.extend((int(label), run) for run in np.split(pix, cuts))
        return runs

    def _expand(self, k: int) -> list[int]:
        new = []
        runs = self._runs(k)
        while any(lab == 0 for lab, _ in runs):
            for lab, run in runs:
                mid = tuple(int(v) for v in _middle(run))
                if lab == 0 and self.owner[mid] == 0:
                    new.append(self._new_region(mid))
            runs = self._runs(k)
        for lab, run in runs:
            key = (min(k, lab), max(k, lab))
            members = {tuple(p) for p in run.tolist()}
            if any(p in members for p in self._pair_gates.get(key, [])):
                continue  # this border already has its gateway (made from the other side)
            out = tuple(int(v) for v in _middle(run))
            inside = next((out[0] + dr, out[1] + dc) for dr, dc in _NEIGH4
                          if self.owner[out[0] + dr, out[1] + dc] == k)
            point = (np.asarray(out) + np.asarray(inside)) / 2.0 + 0.5
            self.gateways.append((point, k - 1, lab - 1, inside, out))
            self._pair_gates.setdefault(key, []).extend([inside, out])
        return new


def _middle(run: np.ndarray) -> np.ndarray:
    mean = run.mean(axis=0)
    return run[np.argmin(((run - mean) ** 2).sum(axis=1))]


# ---------------------------------------------------------------------- graphs
def _gateway_graph(cspace: CSpace, dec: Decomposition, centre_pts: list[np.ndarray],
                   centre_kind: str, name: str, keep_gateways: bool,
                   link_gateways: bool) -> WaypointGraph:
    """Nodes: per-region points (``centre_pts[i]``: ``(n_i, 2)`` continuous raster) and gateways.

    Each region's points are joined to each other and to the gateways on its border (and, with
    ``link_gateways``, those gateways to each other: a region is convex, so its border points
    see each other). With ``keep_gateways`` false a gateway is left out wherever the points of
    its two regions see each other directly. Every candidate edge is checked for line of sight
    in one vectorised call.
    """
    nodes = [cspace.to_world(pts) for pts in centre_pts]
    sizes = np.cumsum([0] + [len(p) for p in centre_pts])
    ids = [np.arange(sizes[i], sizes[i + 1]) for i in range(len(centre_pts))]
    kinds = [centre_kind] * int(sizes[-1])
    members = [list(i) for i in ids]  # node ids in each region's clique
    cross = []  # (point in a, point in b) pairs that may replace a gateway
    extra = []  # (gateway node, region, pixel of that region beside the gateway)
    n = int(sizes[-1])
    gate_nodes = []
    for _point, ra, rb, in_a, out_b in dec.gateways:
        if not keep_gateways:
            pairs = [(i, j) for i in ids[ra] for j in ids[rb]]
            cross.append(pairs)
        gate_nodes.append(n)
        members[ra].append(n)
        members[rb].append(n)
        extra.append(((n, ra, in_a), (n, rb, out_b)))
        n += 1
    gate_pts = np.array([g[0] for g in dec.gateways]).reshape(-1, 2)
    pts = np.vstack(nodes + [cspace.to_world(gate_pts)])
    kinds += ["gateway"] * len(dec.gateways)
    point_of = np.zeros(n, dtype=bool)
    point_of[: int(sizes[-1])] = True
    cand = []
    for mem in members:
        mem = np.array(mem)
        i, j = np.triu_indices(len(mem), k=1)
        a, b = mem[i], mem[j]
        if not link_gateways:  # gateway - gateway pairs only through a region point
            keep = point_of[a] | point_of[b]
            a, b = a[keep], b[keep]
        cand.append(np.stack([a, b], axis=1))
    flat_cross = [p for ps in cross for p in ps]
    cand.append(np.array(flat_cross, dtype=int).reshape(-1, 2))
    cand = np.unique(np.sort(np.vstack(cand), axis=1), axis=0)
    ok = cspace.line_of_sight(pts[cand[:, 0]], pts[cand[:, 1]]) if len(cand) else np.zeros(0, bool)
    good = {tuple(e) for e in cand[ok].tolist()}
    drop = np.zeros(n, dtype=bool)
    if not keep_gateways:
        for g, pairs in zip(gate_nodes, cross, strict=True):
            drop[g] = bool(pairs) and all(tuple(sorted(p)) in good for p in pairs)
    # Non-rectangular regions: a region point that cannot see its gateway steps through the
    # pixel just inside the border instead.
    more_pts, more_edges = [], []
    for pair in extra:
        for g, r, pix in pair:
            if drop[g]:
                continue
            for i in ids[r]:
                if tuple(sorted((int(i), g))) not in good:
                    h = n + len(more_pts)
                    more_pts.append(cspace.px_centre(pix))
                    more_edges += [(int(i), h), (h, g)]
    edges = [e for e in good if not (drop[e[0]] or drop[e[1]])] + more_edges
    pts = np.vstack([pts] + [np.array(more_pts).reshape(-1, 2)])
    kinds += ["gateway"] * len(more_pts)
    keep = np.r_[~drop, np.ones(len(more_pts), dtype=bool)]
    remap = np.cumsum(keep) - 1
    edges = remap[np.array(edges, dtype=int).reshape(-1, 2)]
    stats = {"regions": len(dec.regions), "gateways": len(dec.gateways), "grower": dec.grower}
    kinds = [k for k, f in zip(kinds, keep, strict=True) if f]
    return WaypointGraph(cspace, pts[keep], edges, kinds, name, stats=stats, regions=dec.regions)


def attraction_points(cspace: CSpace, dec: Decomposition, blur_cells: float = 1.5,
                      top: float = 0.2) -> list[np.ndarray]:
    """Algorithm 3: per region, centroids of the brightest ``top`` share of its pixels in the
    box-blurred free-space image; ``(n_i, 2)`` continuous raster points per region."""
    size = max(1, int(round(blur_cells * cspace.px_per_cell)) | 1)  # odd box, pixels
    floor = (cspace.maze.raster(cspace.px_per_cell) == 255).astype(np.float32)
    bright = cv2.blur(floor, (size, size), borderType=cv2.BORDER_CONSTANT)
    out = []
    for pix in dec.regions:
        vals = bright[pix[:, 0], pix[:, 1]]
        thr = np.quantile(vals, 1.0 - top)
        keep = pix[vals >= thr - 1e-6]
        a0, a1, b0, b1 = _window(keep, cspace.shape, 0)
        mask = np.zeros((a1 - a0, b1 - b0), dtype=np.uint8)
        mask[keep[:, 0] - a0, keep[:, 1] - b0] = 1
        n, _, _, cent = cv2.connectedComponentsWithStats(mask, connectivity=8)
        # centroids are (x, y) = (col, row) of pixel indices; +0.5 to pixel-centre coordinates
        out.append(cent[1:, ::-1] + (a0 + 0.5, b0 + 0.5))
    return out


def build_regions(cspace: CSpace, rng: np.random.Generator, grower: str = "rectangle",
                  name: str = "convex", link_gateways: bool = True) -> WaypointGraph:
    """Region centres and gateways (algorithm 2 with the chosen grower).

    ``link_gateways`` also joins the gateways of one region to each other (they see each other
    across the convex region), so a path may cross a region without visiting its centre.
    """
    dec = Decomposition(cspace, rng, grower)
    return _gateway_graph(cspace, dec, [c[None] for c in dec.centres], "centre", name, True,
                          bool(link_gateways))


def build_attraction(cspace: CSpace, rng: np.random.Generator, blur_cells: float = 1.5,
                     top: float = 0.2, link_gateways: bool = True,
                     keep_gateways: bool = True) -> WaypointGraph:
    """Attraction points instead of geometric centres (algorithm 3 on rectangular regions).

    The reference builds regions with gateways but leaves them out of the final graph. With
    ``keep_gateways`` false, a gateway is left out wherever the attraction points on its two
    sides see each other; by default gateways stay, because with ``link_gateways`` they let a
    path cross a room from door to door instead of through its bright spots (on the generated
    room layouts this takes the mean path ratio from about 1.2 to 1.05 for some 20 % more nodes).
    """
    dec = Decomposition(cspace, rng, "rectangle")
    pts = attraction_points(cspace, dec, blur_cells, top)
    g = _gateway_graph(cspace, dec, pts, "attraction", "attraction", bool(keep_gateways),
                       bool(link_gateways))
    g.stats.update(blur_cells=blur_cells, top=top)
    return g
