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

    The rectangle grower runs compiled (:func:`planners._kernels.decompose`); the flood-fill and
    line-of-sight growers run here, one region at a time.

    Attributes:
        owner: ``(Hp, Wp)`` int32: -1 blocked, else the region index of each free pixel.
        n: number of regions.
        centres: ``(n, 2)`` continuous raster (row, col) points, one per region.
        gates: ``(G, 6)`` int ``(region_a, region_b, in_r, in_c, out_r, out_c)``: the pixels of
            ``a`` and ``b`` on either side of each gateway.
        points: ``(G, 2)`` continuous raster point of each gateway (the middle of the two pixels).
        rects: ``(n, 4)`` inclusive ``(r0, r1, c0, c1)`` for rectangles, else None.
    """

    def __init__(self, cspace: CSpace, rng: np.random.Generator, grower: str = "rectangle"):
        if grower not in GROWERS:
            raise ValueError(f"unknown region grower {grower!r}; known: {', '.join(GROWERS)}")
        self.cspace = cspace
        self.grower = grower
        self.rects = None
        if grower == "rectangle":
            from planners._kernels import decompose

            owner, rects, gates = decompose(cspace.free_px, float(rng.random()))
            self.owner, self.rects, self.gates = owner, rects, gates.reshape(-1, 6)
            self.centres = np.stack([(rects[:, 0] + rects[:, 1] + 1) / 2.0,
                                     (rects[:, 2] + rects[:, 3] + 1) / 2.0], axis=1)
        else:
            self._python(cspace, rng, GROWERS[grower])
        self.n = len(self.centres)
        g = self.gates
        self.points = ((g[:, 2:4] + g[:, 4:6]) / 2.0 + 0.5).reshape(-1, 2)
        self._regions: list[np.ndarray] | None = None

    @property
    def regions(self) -> list[np.ndarray]:
        """``(M, 2)`` int pixels of each region (row-major within a region), for drawing."""
        if self._regions is None:
            flat = self.owner.ravel()
            idx = np.flatnonzero(flat >= 0)
            order = idx[np.argsort(flat[idx], kind="stable")]
            cuts = np.searchsorted(flat[order], np.arange(1, self.n))
            w = self.owner.shape[1]
            pix = np.stack([order // w, order % w], axis=1).astype(np.int32)
            self._regions = np.split(pix, cuts)
        return self._regions

    # ------------------------------------------------------------------ python growers
    def _python(self, cspace: CSpace, rng: np.random.Generator, grow: Callable) -> None:
        self.grow = grow
        self.owner = np.where(cspace.free_px, 0, -1).astype(np.int32)  # regions from 1
        self._pix: list[np.ndarray] = []
        centres: list[np.ndarray] = []
        self._centres = centres
        self._gates: list[tuple] = []
        self._pair_gates: dict[tuple[int, int], set[tuple[int, int]]] = {}
        while True:
            left = np.argwhere(self.owner == 0)
            if not len(left):
                break
            seed = tuple(int(v) for v in left[int(rng.integers(len(left)))])
            queue = deque([self._new_region(seed)])
            while queue:
                queue.extend(self._expand(queue.popleft()))
        self.owner[self.owner > 0] -= 1  # region ids from 0
        self.centres = np.array(centres, dtype=float).reshape(-1, 2)
        self.gates = np.array(self._gates, dtype=np.int64).reshape(-1, 6)
        self._regions = self._pix

    def _new_region(self, seed: tuple[int, int]) -> int:
        pix = self.grow(self.owner == 0, seed, self.cspace)
        k = len(self._pix) + 1
        self.owner[pix[:, 0], pix[:, 1]] = k
        self._pix.append(pix)
        if self.grower == "los":
            centre = np.asarray(seed, dtype=float) + 0.5  # every pixel of the region sees it
        else:
            mean = pix.mean(axis=0)
            centre = pix[np.argmin(((pix - mean) ** 2).sum(axis=1))] + 0.5
        self._centres.append(centre)
        return k

    def _runs(self, k: int) -> list[tuple[int, np.ndarray]]:
        """Runs of free pixels just outside region ``k``: ``(owner, (L, 2) pixels)``."""
        pix = self._pix[k - 1]
        a0, a1, b0, b1 = _window(pix, self.owner.shape, 1)
        own = self.owner[a0:a1, b0:b1]
        reg = (own == k).astype(np.uint8)
        border = cv2.dilate(reg, _CROSS).astype(bool) & (own >= 0) & (own != k)
        runs = []
        for label in np.unique(own[border]):
            n, lab = cv2.connectedComponents((border & (own == label)).astype(np.uint8),
                                             connectivity=8)
            rr, cc = np.nonzero(lab)
            ids = lab[rr, cc]
            order = np.argsort(ids, kind="stable")
            px = np.stack([rr[order] + a0, cc[order] + b0], axis=1)
            cuts = np.searchsorted(ids[order], np.arange(2, n))
            runs.extend((int(label), run) for run in np.split(px, cuts))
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
            marks = self._pair_gates.setdefault(key, set())
            if any(tuple(p) in marks for p in run.tolist()):
                continue  # this border already has its gateway (made from the other side)
            out = tuple(int(v) for v in _middle(run))
            inside = next((out[0] + dr, out[1] + dc) for dr, dc in _NEIGH4
                          if self.owner[out[0] + dr, out[1] + dc] == k)
            self._gates.append((k - 1, lab - 1, *inside, *out))
            marks.update((inside, out))
        return new


def _middle(run: np.ndarray) -> np.ndarray:
    mean = run.mean(axis=0)
    return run[np.argmin(((run - mean) ** 2).sum(axis=1))]


# ---------------------------------------------------------------------- graphs
def _pairs_within(groups: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Every unordered pair of ``members`` that share a group; ``groups`` sorted. ``(P, 2)``."""
    n = len(groups)
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    first = np.r_[0, np.flatnonzero(np.diff(groups)) + 1]
    size = np.diff(np.r_[first, n])
    end = np.repeat(first + size, size)
    idx = np.arange(n)
    later = end - idx - 1
    a = np.repeat(idx, later)
    offs = np.arange(len(a)) - np.repeat(np.cumsum(later) - later, later)
    b = a + 1 + offs
    return np.stack([members[a], members[b]], axis=1)


def _unique_pairs(pairs: np.ndarray, n: int) -> np.ndarray:
    """Sorted unique undirected pairs ``(P, 2)`` of node ids below ``n``."""
    if not len(pairs):
        return pairs.reshape(0, 2).astype(np.int64)
    lo, hi = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    code = np.unique(lo.astype(np.int64) * n + hi)
    return np.stack([code // n, code % n], axis=1)


def _gateway_graph(cspace: CSpace, dec: Decomposition, pts: np.ndarray, reg_of: np.ndarray,
                   centre_kind: str, name: str, keep_gateways: bool,
                   link_gateways: bool) -> WaypointGraph:
    """Nodes: region points (``pts`` ``(P, 2)`` continuous raster, region ``reg_of`` each) and
    gateways.

    Each region's points are joined to each other and to the gateways on its border (and, with
    ``link_gateways``, those gateways to each other: a region is convex, so its border points
    see each other). With ``keep_gateways`` false a gateway is left out wherever the points of
    its two regions see each other directly. Every candidate edge is checked with the exact
    engine in one vectorised call; a region point that cannot see a gateway of its region
    steps through the pixel just inside the border instead.
    """
    n_pts, gates = len(pts), dec.gates
    n_gate = len(gates)
    gate_ids = n_pts + np.arange(n_gate)
    nodes = np.vstack([cspace.to_world(pts), cspace.to_world(dec.points)]).reshape(-1, 2)
    # members of each region's clique: (region, node, is_point)
    grp = np.r_[reg_of, gates[:, 0], gates[:, 1]]
    mem = np.r_[np.arange(n_pts), gate_ids, gate_ids]
    order = np.lexsort((mem, grp))
    pairs = _pairs_within(grp[order], mem[order])
    if not link_gateways:  # gateway - gateway pairs only through a region point
        pairs = pairs[(pairs < n_pts).any(axis=1)]
    cross = np.zeros((0, 3), dtype=np.int64)  # (gateway index, point in a, point in b)
    if not keep_gateways and n_gate:
        by_reg = np.argsort(reg_of, kind="stable")
        first = np.searchsorted(reg_of[by_reg], np.arange(dec.n + 1))
        na = first[gates[:, 0] + 1] - first[gates[:, 0]]
        nb = first[gates[:, 1] + 1] - first[gates[:, 1]]
        g_idx = np.repeat(np.arange(n_gate), na * nb)
        k = np.arange(len(g_idx)) - np.repeat(np.cumsum(na * nb) - na * nb, na * nb)
        pa = by_reg[first[gates[g_idx, 0]] + k // nb[g_idx]]
        pb = by_reg[first[gates[g_idx, 1]] + k % nb[g_idx]]
        cross = np.stack([g_idx, pa, pb], axis=1)
        pairs = np.vstack([pairs, cross[:, 1:]])
    pairs = _unique_pairs(pairs, len(nodes))
    ok = cspace.line_of_sight(nodes[pairs[:, 0]], nodes[pairs[:, 1]]) if len(pairs) else \
        np.zeros(0, bool)
    good = pairs[ok]
    drop = np.zeros(len(nodes), dtype=bool)
    if len(cross):
        code = good[:, 0] * len(nodes) + good[:, 1]
        seen = np.isin(np.minimum(cross[:, 1], cross[:, 2]) * len(nodes)
                       + np.maximum(cross[:, 1], cross[:, 2]), code)
        all_seen = np.ones(n_gate, dtype=bool)
        np.logical_and.at(all_seen, cross[:, 0], seen)
        has = np.zeros(n_gate, dtype=bool)
        has[cross[:, 0]] = True
        drop[gate_ids] = all_seen & has
    # a region point that cannot see one of its gateways steps through the pixel beside it
    want = []
    for side in (0, 1):
        reg = gates[:, side]
        by_reg = np.argsort(reg_of, kind="stable")
        first = np.searchsorted(reg_of[by_reg], np.arange(dec.n + 1))
        cnt = first[reg + 1] - first[reg]
        g_idx = np.repeat(np.arange(n_gate), cnt)
        k = np.arange(len(g_idx)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        p = by_reg[first[reg[g_idx]] + k]
        want.append(np.stack([g_idx, p, np.full(len(p), side)], axis=1))
    want = np.vstack(want) if want else np.zeros((0, 3), np.int64)
    want = want[~drop[n_pts + want[:, 0]]]
    gnode = n_pts + want[:, 0]
    lo, hi = np.minimum(gnode, want[:, 1]), np.maximum(gnode, want[:, 1])
    miss = want[~np.isin(lo * len(nodes) + hi, good[:, 0] * len(nodes) + good[:, 1])]
    px = np.where(miss[:, 2:3] == 0, gates[miss[:, 0], 2:4], gates[miss[:, 0], 4:6])
    more = cspace.px_centre(px).reshape(-1, 2)
    extra = len(nodes) + np.arange(len(miss))
    more_edges = np.vstack([np.stack([miss[:, 1], extra], axis=1),
                            np.stack([extra, n_pts + miss[:, 0]], axis=1)])
    nodes = np.vstack([nodes, more])
    edges = np.vstack([good[~(drop[good[:, 0]] | drop[good[:, 1]])], more_edges])
    kinds = np.array([centre_kind] * n_pts + ["gateway"] * (n_gate + len(miss)), dtype=object)
    keep = np.r_[~drop[: n_pts + n_gate], np.ones(len(miss), dtype=bool)]
    remap = np.cumsum(keep) - 1
    stats = {"regions": int(dec.n), "gateways": int(n_gate), "grower": dec.grower,
             # the candidate edges were checked above; the steps through a border pixel stay
             # inside a rectangle and between 8-neighbouring free pixels (cspace.py)
             "edges_checked": dec.rects is not None}
    g = WaypointGraph(cspace, nodes[keep], remap[edges], kinds[keep].tolist(), name,
                      stats=stats, regions=None)
    g.decomposition = dec
    return g


def floor_image(cspace: CSpace) -> np.ndarray:
    """``cspace.shape`` float32: 1 where a pixel's centre is on the floor (off every wall and
    hole), 0 elsewhere: the overhead map that algorithm 3 blurs."""
    from maze.geometry import EPS

    return cspace.geometry.fit_raster(cspace.raster, 2 * EPS, 0.0).astype(np.float32)


def blurred_floor(cspace: CSpace, blur: float) -> np.ndarray:
    """Algorithm 3's box blur of :func:`floor_image` with a box of side ``blur`` metres (an odd
    number of pixels); ``cspace.shape`` float32 in [0, 1]."""
    size = max(1, int(round(blur / cspace.res)) | 1)
    return cv2.blur(floor_image(cspace), (size, size), borderType=cv2.BORDER_CONSTANT)


def attraction_points(cspace: CSpace, dec: Decomposition, blur: float = 0.03,
                      top: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 3: per region, centroids of the connected blobs of the brightest ``top`` share
    of its pixels in the box-blurred floor image (box side ``blur`` metres).

    Returns:
        ``(points, region)``: ``(P, 2)`` continuous raster points and the region of each.
    """
    bright = blurred_floor(cspace, blur)
    own = dec.owner
    flat = own.ravel()
    idx = np.flatnonzero(flat >= 0)
    reg = flat[idx]
    val = bright.ravel()[idx]
    order = np.lexsort((-val, reg))  # per region, brightest first
    reg_s = reg[order]
    first = np.searchsorted(reg_s, np.arange(dec.n + 1))
    size = np.diff(first)
    # the threshold: the value at the (1 - top) quantile of each region (kept: >= it)
    rank = np.arange(len(order)) - np.repeat(first[:-1], size)
    cut = np.maximum(np.ceil(top * size).astype(np.int64), 1)
    thr_pos = first[:-1] + np.minimum(cut, size) - 1
    thr = np.full(dec.n, np.inf)
    has = size > 0
    thr[has] = val[order][thr_pos[has]]
    keep_mask = np.zeros(own.size, dtype=bool)
    keep_mask[idx] = val >= thr[reg] - 1e-6
    del rank
    mask = keep_mask.reshape(own.shape).astype(np.uint8)
    n, lab = cv2.connectedComponents(mask, connectivity=8)
    # a blob may run across a region border: split blobs by region
    sel = np.flatnonzero(keep_mask)
    key = lab.ravel()[sel].astype(np.int64) * (dec.n + 1) + flat[sel]
    uniq, inv = np.unique(key, return_inverse=True)
    w = own.shape[1]
    r, c = sel // w, sel % w
    cnt = np.bincount(inv)
    pts = np.stack([np.bincount(inv, r) / cnt, np.bincount(inv, c) / cnt], axis=1) + 0.5
    return pts, (uniq % (dec.n + 1)).astype(np.int64)


def build_regions(cspace: CSpace, rng: np.random.Generator, grower: str = "rectangle",
                  name: str = "convex", link_gateways: bool = True) -> WaypointGraph:
    """Region centres and gateways (algorithm 2 with the chosen grower).

    ``link_gateways`` also joins the gateways of one region to each other (they see each other
    across the convex region), so a path may cross a region without visiting its centre.
    """
    dec = Decomposition(cspace, rng, grower)
    return _gateway_graph(cspace, dec, dec.centres, np.arange(dec.n), "centre", name, True,
                          bool(link_gateways))


def build_attraction(cspace: CSpace, rng: np.random.Generator, blur: float = 0.03,
                     top: float = 0.2, link_gateways: bool = True,
                     keep_gateways: bool = True) -> WaypointGraph:
    """Attraction points instead of geometric centres (algorithm 3 on rectangular regions).

    The reference builds regions with gateways but leaves them out of the final graph. With
    ``keep_gateways`` false, a gateway is left out wherever the attraction points on its two
    sides see each other; by default gateways stay, because with ``link_gateways`` they let a
    path cross a room from door to door instead of through its bright spots (on the generated
    room layouts this takes the mean path ratio from about 1.2 to 1.05 for some 20 % more nodes).

    Args:
        blur: side of algorithm 3's box blur, metres.
        top: share of each region's brightest pixels kept.
    """
    dec = Decomposition(cspace, rng, "rectangle")
    pts, reg_of = attraction_points(cspace, dec, blur, top)
    g = _gateway_graph(cspace, dec, pts, reg_of, "attraction", "attraction",
                       bool(keep_gateways), bool(link_gateways))
    g.stats.update(blur=blur, top=top)
    return g
