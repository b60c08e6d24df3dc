"""Controllers on learnt dynamics clusters: ``knn`` (reference, 4.2.2) and ``pid`` (4.2.3).

The (acceleration, command) quads of random rollouts (:mod:`controllers.dynamics`) are clustered
with k-means. To act, a desired ball acceleration is looked up among the clusters' accelerations
and the command interpolated from the k nearest clusters (inverse-distance weights), then clipped
at +-8 degrees as a guard against outliers.

``knn`` asks for the constant acceleration that would carry the ball from where it is, at its
current velocity, onto the target in ``horizon`` seconds: ``a = 2 (e - v T) / T^2``.
``pid`` asks for ``a = kp e + ki int(e) - kd v``: the reference's PID on the same lookup.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.cluster.vq import kmeans2
from scipy.spatial import cKDTree

from controllers.base import Controller, Physics, read_state
from controllers.dynamics import SamplePlan, Samples, load_or_collect


class ClusterLookup:
    """Reverse lookup from a desired acceleration to a command over (acc, cmd) clusters.

    Args:
        centroids: ``(K, 4)`` rows ``(acc_x, acc_y, cmd_x, cmd_y)``, m/s^2 and rad.
        k: neighbours interpolated per lookup (1: the nearest cluster's command).
    """

    def __init__(self, centroids: np.ndarray, k: int = 4) -> None:
        c = np.asarray(centroids, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 4 or len(c) < 1:
            raise ValueError(f"centroids must be (K, 4) rows (acc_x, acc_y, cmd_x, cmd_y), "
                             f"got shape {c.shape}")
        if not 1 <= k <= len(c):
            raise ValueError(f"k must be in [1, {len(c)}], got {k}")
        self.centroids, self.k = c, int(k)
        self._tree = cKDTree(c[:, :2])

    @classmethod
    def fit(cls, quads: np.ndarray, n_clusters: int = 100, k: int = 4,
            rng: np.random.Generator | None = None) -> ClusterLookup:
        """Cluster ``(N, 4)`` quads with k-means (features scaled to unit spread first).

        Args:
            quads: rows ``(acc_x, acc_y, cmd_x, cmd_y)``.
            n_clusters: k-means clusters.
            k: neighbours per lookup.
            rng: seeded generator of the k-means initialisation.
        """
        q = np.asarray(quads, dtype=np.float64)
        if len(q) < n_clusters:
            raise ValueError(f"{len(q)} samples are too few for {n_clusters} clusters")
        scale = q.std(axis=0)
        scale[scale == 0] = 1.0
        rng = rng if rng is not None else np.random.default_rng(0)
        centroids, labels = kmeans2(q / scale, n_clusters, minit="++", seed=rng)
        # Empty clusters keep their initial point; drop them so every centroid is data.
        used = np.bincount(labels, minlength=n_clusters) > 0
        return cls(centroids[used] * scale, k=min(k, int(used.sum())))

    def __call__(self, acc) -> np.ndarray:
        """The command ``(2,)`` in rad for a desired acceleration ``(2,)`` in m/s^2."""
        dist, idx = self._tree.query(np.asarray(acc, dtype=np.float64), k=self.k)
        dist, idx = np.atleast_1d(dist), np.atleast_1d(idx)
        if dist[0] < 1e-12:
            return self.centroids[idx[0], 2:].copy()
        w = 1.0 / dist
        return (w[:, None] * self.centroids[idx, 2:]).sum(axis=0) / w.sum()


def learn_lookup(physics: Physics, plan: SamplePlan | None = None, n_clusters: int = 100,
                 k: int = 4, seed: int = 0, samples: Samples | None = None) -> ClusterLookup:
    """The cluster lookup of ``physics`` (samples from the cache, collected when missing)."""
    samples = samples if samples is not None else load_or_collect(physics, plan)
    return ClusterLookup.fit(samples.quads(), n_clusters, k, rng=np.random.default_rng(seed))


class KnnController(Controller):
    """Desired acceleration from the position error, command by cluster lookup (reference, 4.2.2).

    Args:
        physics: the board's physics.
        horizon: time in which the ball should reach the target, s.
        max_acc: desired accelerations are limited to this norm, m/s^2.
        clip_deg: commands are clipped at +-this, degrees (the reference's safety clip).
        n_clusters: k-means clusters.
        k: clusters interpolated per lookup.
        n_commands: random commands sampled (see :class:`~controllers.dynamics.SamplePlan`).
        seed: seed of sampling and clustering.
        lookup: a ready lookup (then nothing is sampled).
    """

    name = "knn"

    def __init__(
        self,
        physics: Physics,
        horizon: float = 0.3,
        max_acc: float = 0.5,
        clip_deg: float = 8.0,
        n_clusters: int = 100,
        k: int = 4,
        n_commands: int = 1500,
        seed: int = 0,
        lookup: ClusterLookup | None = None,
    ) -> None:
        super().__init__(physics)
        if horizon <= 0 or max_acc <= 0 or clip_deg <= 0:
            raise ValueError(f"need horizon, max_acc, clip_deg > 0; got {horizon}, {max_acc}, "
                             f"{clip_deg}")
        self.horizon, self.max_acc = float(horizon), float(max_acc)
        self.clip = math.radians(clip_deg)
        self.lookup = lookup if lookup is not None else learn_lookup(
            physics, SamplePlan(n_commands=int(n_commands), seed=int(seed)), n_clusters, k, seed)

    def desired_acc(self, error: np.ndarray, vel: np.ndarray) -> np.ndarray:
        t = self.horizon
        return 2.0 * (error - vel * t) / t**2

    def command(self, acc: np.ndarray) -> np.ndarray:
        """Tilt command (rad) for a desired acceleration (m/s^2), norm-limited then clipped."""
        norm = float(np.linalg.norm(acc))
        if norm > self.max_acc:
            acc = acc * (self.max_acc / norm)
        return np.clip(self.lookup(acc), -self.clip, self.clip)

    def act(self, obs: dict, target_xy) -> np.ndarray:
        state = read_state(obs["observation"], self.dt)
        error = self.target(target_xy) - state.pos
        return self.tilt_to_action(self.command(self.desired_acc(error, state.vel)))


class PidController(KnnController):
    """A PID on the position error whose output is looked up in the clusters (reference, 4.2.3).

    ``a = kp e + ki int(e) dt - kd v``: the derivative acts on the measured velocity, so a new
    waypoint does not kick; the integral is reset when the target moves and limited (anti-windup).
    The reference's gains (0.5, 0.01, 0.001 on its own units) are the starting point; on this
    board they barely move a steel ball (0.04 m/s^2 at 8 cm), so the defaults are re-tuned.

    Args:
        physics: the board's physics.
        kp: (m/s^2) per m.
        ki: (m/s^2) per (m s).
        kd: (m/s^2) per (m/s).
        i_limit: bound of the integral, m s.
        max_acc, clip_deg, n_clusters, k, n_commands, seed, lookup: as :class:`KnnController`.
    """

    name = "pid"

    def __init__(self, physics: Physics, kp: float = 25.0, ki: float = 2.0, kd: float = 9.0,
                 i_limit: float = 0.01, max_acc: float = 0.5, clip_deg: float = 8.0,
                 n_clusters: int = 100, k: int = 4, n_commands: int = 1500, seed: int = 0,
                 lookup: ClusterLookup | None = None) -> None:
        super().__init__(physics, max_acc=max_acc, clip_deg=clip_deg, n_clusters=n_clusters, k=k,
                         n_commands=n_commands, seed=seed, lookup=lookup)
        if kp < 0 or ki < 0 or kd < 0 or i_limit < 0:
            raise ValueError(f"PID gains and i_limit must be >= 0, got {kp}, {ki}, {kd}, {i_limit}")
        self.kp, self.ki, self.kd, self.i_limit = float(kp), float(ki), float(kd), float(i_limit)
        self._integral = np.zeros(2)
        self._target: np.ndarray | None = None

    def reset(self, obs: dict) -> None:
        self._integral = np.zeros(2)
        self._target = None

    def desired_acc(self, error: np.ndarray, vel: np.ndarray) -> np.ndarray:
        self._integral = np.clip(self._integral + error * self.dt, -self.i_limit, self.i_limit)
        return self.kp * error + self.ki * self._integral - self.kd * vel

    def act(self, obs: dict, target_xy) -> np.ndarray:
        target = self.target(target_xy)
        if self._target is None or not np.array_equal(target, self._target):
            self._integral = np.zeros(2)
            self._target = target
        return super().act(obs, target)
