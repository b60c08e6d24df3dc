"""Curiosity-driven planning: fixations and saccades with a square fovea (reference, algorithm 1).

Reference, section 4.1.2. Around the gaze a square fovea limits what is seen. A flood fill
inside it gives the *directly accessible space*; its pixels on the fovea's border, minus what
earlier fixations have already seen (which masks the direction the gaze came from), form the
curiosity vector: each connected run of such border pixels along one side of the fovea is one
unexplored direction. The gaze
saccades to one, the new fixation becomes a node joined to the previous one, and the direction
is marked explored. At a dead end the gaze backtracks along the graph to the latest node with
curiosity left; exploration ends when no node has any.

Choices where the reference is silent, so that every edge keeps line of sight with clearance and
every free place ends up in view of a node (queries attach by line of sight):

- A direction whose border run is hidden behind a corner is approached by saccading to the
  visible pixel nearest to the hidden part farthest from the gaze (typically the turn itself).
- Pockets of the accessible space hidden from the gaze and seen by no fixation (a short dead
  end beside a corridor) are directions too.
- Loops are closed: a saccade to a border target near an existing node that the gaze can see
  goes to that node instead of duplicating it, and a new fixation links to every node it sees.
- Every fixation, saccade back to an existing node and backtracking step counts one foveal step.
"""

from __future__ import annotations

from collections import deque

import cv2
import numpy as np

from planners.cspace import CSpace
from planners.graph import WaypointGraph


class _Explorer:
    def __init__(self, cspace: CSpace, fovea_px: int, merge_px: float, min_pocket_px: int):
        self.cs = cspace
        self.h = fovea_px // 2
        self.merge_px = merge_px
        self.min_pocket = min_pocket_px
        self.seen = np.zeros(cspace.shape, dtype=bool)
        self.nodes: list[tuple[int, int]] = []
        self.pending: list[list[tuple]] = []
        self.adj: list[set[int]] = []
        self.steps = 0

    # ------------------------------------------------------------------ one fixation
    def fixate(self, p: tuple[int, int]) -> list[tuple]:
        """Look around pixel ``p``; update what has been seen; return the new directions."""
        cs, h = self.cs, self.h
        r0, c0 = max(p[0] - h, 0), max(p[1] - h, 0)
        r1, c1 = min(p[0] + h, cs.shape[0] - 1), min(p[1] + h, cs.shape[1] - 1)
        win = cs.free_px[r0:r1 + 1, c0:c1 + 1].astype(np.uint8)
        _, lab = cv2.connectedComponents(win, connectivity=4)
        acc = lab == lab[p[0] - r0, p[1] - c0]
        vis = self._visible(p, acc, r0, c0)
        seen = self.seen[r0:r1 + 1, c0:c1 + 1]
        hidden = (acc & ~vis & ~seen).astype(np.uint8)
        n_pk, pk_lab, pk_stats, _ = cv2.connectedComponentsWithStats(hidden, connectivity=8)
        pc = np.array(p) - (r0, c0)

        def frontier_of(k: int):
            pocket = pk_lab == k
            front = np.argwhere(cv2.dilate(pocket.astype(np.uint8), np.ones((3, 3), np.uint8))
                                .astype(bool) & vis)
            far = np.argwhere(pocket)
            if not len(front):  # joined only through a passage finer than the sampled sight:
                near = far[np.argmin(((far - pc) ** 2).sum(axis=1))]  # aim at its nearest pixel
                return None if (near == pc).all() else (int(near[0] + r0), int(near[1] + c0))
            # the hidden pixel farthest from the gaze, then the visible pixel closest to it
            tip = far[np.argmax(((far - pc) ** 2).sum(axis=1))]
            t = front[np.argmin(((front - tip) ** 2).sum(axis=1))]
            return None if (t == pc).all() else (int(t[0] + r0), int(t[1] + c0))

        dirs, used_pockets = [], set()
        for side in _sides(acc.shape):
            on = acc[side[:, 0], side[:, 1]] & ~seen[side[:, 0], side[:, 1]]
            for run in _runs(on):
                mid = side[run[len(run) // 2]]
                gmid = (int(mid[0] + r0), int(mid[1] + c0))
                if vis[mid[0], mid[1]]:
                    dirs.append(("ring", gmid, gmid))
                    continue
                k = int(pk_lab[mid[0], mid[1]])
                t = frontier_of(k) if k else None
                if t is not None:
                    used_pockets.add(k)
                    dirs.append(("ring", t, gmid))
        for k in range(1, n_pk):
            if k in used_pockets or pk_stats[k, cv2.CC_STAT_AREA] < self.min_pocket:
                continue
            t = frontier_of(k)
            if t is not None:
                dirs.append(("pocket", t, np.argwhere(pk_lab == k) + (r0, c0)))
        interior = np.zeros_like(vis)
        interior[1:-1, 1:-1] = vis[1:-1, 1:-1]
        self.seen[r0:r1 + 1, c0:c1 + 1] |= interior
        self.vis_window = (r0, c0, vis)
        return dirs

    def _visible(self, p: tuple[int, int], acc: np.ndarray, r0: int, c0: int) -> np.ndarray:
        """Which accessible pixels of the fovea the gaze sees: exact line of sight to a lattice
        of at most about 64 x 64 of them (and to every border pixel), each other pixel taking
        the answer of its lattice cell's sample. What is seen only guides the exploration;
        every saccade and link is checked exactly."""
        cs = self.cs
        k = max(1, int(np.ceil(max(acc.shape) / 64)))
        sub = np.zeros_like(acc)
        sub[k // 2::k, k // 2::k] = True
        sub[0, :] = sub[-1, :] = sub[:, 0] = sub[:, -1] = True
        probe = np.argwhere(acc & sub)
        vis = np.zeros_like(acc)
        if not len(probe):
            return vis
        sight = cs.line_of_sight(np.broadcast_to(cs.px_centre(p), (len(probe), 2)),
                                 cs.px_centre(probe + (r0, c0)))
        vis[probe[sight, 0], probe[sight, 1]] = True
        if k > 1:
            from scipy import ndimage

            # every pixel takes the answer of the nearest probe
            _, idx = ndimage.distance_transform_edt(~(acc & sub), return_indices=True)
            vis = vis[idx[0], idx[1]] & acc
        return vis

    def reach(self, u: int, t: tuple[int, int]) -> tuple[int, int] | None:
        """The pixel nearest ``t`` on the segment from node ``u`` to ``t`` that ``u`` sees
        exactly (bisection), or None when that is ``u``'s own pixel."""
        cs = self.cs
        a = np.asarray(self.nodes[u], dtype=float)
        b = np.asarray(t, dtype=float)
        lam = np.linspace(1.0, 0.0, 17)[:-1]
        pix = np.floor(a + 0.5 + lam[:, None] * (b - a)).astype(int)
        ok = cs.free_px[pix[:, 0], pix[:, 1]]
        ok[ok] = cs.line_of_sight(np.broadcast_to(cs.px_centre(self.nodes[u]), (int(ok.sum()), 2)),
                                  cs.px_centre(pix[ok]))
        hit = np.flatnonzero(ok)
        if not len(hit):
            return None
        q = tuple(int(v) for v in pix[hit[0]])
        return None if q == tuple(self.nodes[u]) else q

    def still_curious(self, d: tuple) -> bool:
        if d[0] == "ring":
            return not self.seen[d[2]]
        return float((~self.seen[d[2][:, 0], d[2][:, 1]]).mean()) > 0.5

    # ------------------------------------------------------------------ graph
    def add_node(self, p: tuple[int, int], rng: np.random.Generator) -> int:
        dirs = self.fixate(p)
        order = rng.permutation(len(dirs)) if dirs else []
        self.nodes.append(p)
        self.pending.append([dirs[i] for i in order])
        self.adj.append(set())
        self.steps += 1
        i = len(self.nodes) - 1
        # Link to every existing node this fixation sees inside its fovea (loop closure),
        # checked exactly.
        r0, c0, vis = self.vis_window
        cand = []
        for j, (r, c) in enumerate(self.nodes[:-1]):
            rr, cc = r - r0, c - c0
            if 0 <= rr < vis.shape[0] and 0 <= cc < vis.shape[1] and vis[rr, cc]:
                cand.append(j)
        if cand:
            cs = self.cs
            ok = cs.line_of_sight(np.broadcast_to(cs.px_centre(p), (len(cand), 2)),
                                  cs.px_centre(np.array([self.nodes[j] for j in cand])))
            for j, good in zip(cand, ok, strict=True):
                if good:
                    self.link(i, j)
        return i

    def link(self, i: int, j: int) -> None:
        if i != j:
            self.adj[i].add(j)
            self.adj[j].add(i)

    def hops(self, a: int, b: int) -> int:
        """Graph distance in edges (the gaze backtracks along the graph)."""
        if a == b:
            return 0
        dist = {a: 0}
        q = deque([a])
        while q:
            u = q.popleft()
            for v in self.adj[u]:
                if v not in dist:
                    dist[v] = dist[u] + 1
                    if v == b:
                        return dist[v]
                    q.append(v)
        return 1  # not joined (a new component): one saccade

    def near_node(self, t: tuple[int, int], u: int) -> int | None:
        if len(self.nodes) < 2:
            return None
        pts = np.array(self.nodes)
        d = np.abs(pts - np.array(t)).max(axis=1).astype(float)
        d[u] = np.inf
        cand = np.nonzero(d <= self.merge_px)[0]
        if not len(cand):
            return None
        cand = cand[np.argsort(d[cand], kind="stable")]
        ok = self.cs.line_of_sight(np.broadcast_to(self.cs.px_centre(self.nodes[u]),
                                                   (len(cand), 2)), self.cs.px_centre(pts[cand]))
        return int(cand[ok][0]) if ok.any() else None


def _sides(shape: tuple[int, int]) -> list[np.ndarray]:
    """The fovea's four border sides as ordered ``(L, 2)`` pixel arrays (corners on the top
    and bottom rows only)."""
    h, w = shape
    rows, cols = np.arange(1, h - 1), np.arange(w)
    out = [np.stack([np.zeros(w, int), cols], 1)]
    if h > 1:
        out.append(np.stack([np.full(w, h - 1), cols], 1))
    if len(rows):
        out.append(np.stack([rows, np.zeros(len(rows), int)], 1))
        if w > 1:
            out.append(np.stack([rows, np.full(len(rows), w - 1)], 1))
    return out


def _runs(on: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the runs of True in a bool sequence."""
    edges = np.diff(np.r_[0, on.astype(np.int8), 0])
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [np.arange(s, e) for s, e in zip(starts, ends, strict=True)]


def build_curiosity(cspace: CSpace, rng: np.random.Generator, fovea: float = 0.1,
                    merge: float = 0.25, min_pocket: float = 2.5e-5) -> WaypointGraph:
    """Algorithm 1 on the C-space raster.

    Args:
        cspace: the configuration space.
        rng: picks the first fixation and the order in which directions are followed.
        fovea: fovea side, metres (made an odd number of pixels).
        merge: a saccade target within ``merge * fovea`` (Chebyshev) of a visible existing node
            goes to that node instead.
        min_pocket: hidden pockets smaller than this (square metres) are not worth a saccade.
    """
    fovea_px = int(round(fovea / cspace.res)) | 1
    ex = _Explorer(cspace, fovea_px, merge * fovea_px,
                   max(1, int(round(min_pocket / cspace.res**2))))
    while True:
        # One exploration per free component without a node (the first is the random start).
        reached = np.zeros(cspace.n_components + 1, dtype=bool)
        for r, c in ex.nodes:
            reached[cspace.labels[r, c]] = True
        left = np.argwhere(cspace.free_px & ~reached[cspace.labels])
        if not len(left):
            break
        start = tuple(int(v) for v in left[int(rng.integers(len(left)))])
        stack = [ex.add_node(start, rng)]
        gaze = stack[-1]
        while stack:
            u = stack[-1]
            d = None
            while ex.pending[u]:
                cand = ex.pending[u].pop()
                if ex.still_curious(cand):
                    d = cand
                    break
            if d is None:  # dead end: backtrack to the latest node with curiosity left
                stack.pop()
                continue
            ex.steps += ex.hops(gaze, u)  # the gaze travels back along the graph first
            target = d[1]
            # Only a border target may close a loop; a turn target must be looked from.
            v = ex.near_node(target, u) if d[0] == "ring" and target == d[2] else None
            if v is not None:
                ex.link(u, v)
                ex.steps += 1
            else:
                target = ex.reach(u, target)  # as far towards the target as u sees exactly
                if target is None:
                    continue
                v = ex.add_node(target, rng)
                ex.link(u, v)
            gaze = v
            stack.append(v)
    nodes = cspace.px_centre(np.array(ex.nodes))
    edges = [(i, j) for i, js in enumerate(ex.adj) for j in js if i < j]
    stats = {"foveal_steps": int(ex.steps), "fixations": len(ex.nodes), "fovea_px": fovea_px,
             "edges_checked": True}
    return WaypointGraph(cspace, nodes, np.array(edges, dtype=int).reshape(-1, 2),
                         ["fixation"] * len(nodes), "curiosity", stats=stats,
                         fovea=fovea_px * cspace.px)
