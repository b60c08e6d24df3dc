"""Running mean / standard deviation normaliser for observations and goals."""

from __future__ import annotations

import numpy as np
import torch


class Normalizer:
    """Normalises features to zero mean and unit variance with running statistics.

    Statistics are merged chunk by chunk with the parallel variance formula (Chan et al.) in
    float64, so feeding data in any chunking gives numpy's mean and population std of all of it.
    Normalised values are clipped to ``+-clip`` so that a rare large input cannot saturate the
    networks (the usual practice of DDPG + HER implementations).

    Args:
        size: number of features.
        eps: lower bound of the standard deviation used to normalise (feature units); keeps
            constant features (std 0) from blowing up.
        clip: bound of the normalised values.
    """

    def __init__(self, size: int, eps: float = 1e-2, clip: float = 5.0) -> None:
        if size <= 0:
            raise ValueError(f"Normalizer size must be positive, got {size}")
        if eps <= 0 or clip <= 0:
            raise ValueError(f"Normalizer eps and clip must be positive: eps={eps}, clip={clip}")
        self.size = int(size)
        self.eps = float(eps)
        self.clip = float(clip)
        self.count = 0
        self.mean = np.zeros(size, dtype=np.float64)
        self._m2 = np.zeros(size, dtype=np.float64)  # sum of squared deviations from the mean

    def update(self, x: np.ndarray) -> None:
        """Adds a chunk of samples ``(N, size)`` (or one sample ``(size,)``) to the statistics."""
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.size)
        if len(x) == 0:
            return
        if not np.isfinite(x).all():
            raise ValueError("Normalizer.update got non-finite values (NaN or inf)")
        n_b = len(x)
        mean_b = x.mean(axis=0)
        m2_b = ((x - mean_b) ** 2).sum(axis=0)
        n = self.count + n_b
        delta = mean_b - self.mean
        self.mean = self.mean + delta * (n_b / n)
        self._m2 = self._m2 + m2_b + delta**2 * (self.count * n_b / n)
        self.count = n

    @property
    def var(self) -> np.ndarray:
        """Population variance of all samples seen, ``(size,)`` (zeros before any update)."""
        return self._m2 / max(self.count, 1)

    @property
    def std(self) -> np.ndarray:
        """Population standard deviation of all samples seen, ``(size,)``."""
        return np.sqrt(self.var)

    def normalize(self, x: np.ndarray) -> np.ndarray:
        """Returns ``clip((x - mean) / max(std, eps), -clip, clip)`` as float32, same shape as x."""
        std = np.maximum(self.std, self.eps)
        out = (np.asarray(x, dtype=np.float64) - self.mean) / std
        return np.clip(out, -self.clip, self.clip).astype(np.float32)

    def state_dict(self) -> dict:
        """Statistics as tensors and numbers (loadable with ``torch.load(weights_only=True)``)."""
        return {
            "size": self.size,
            "eps": self.eps,
            "clip": self.clip,
            "count": self.count,
            "mean": torch.from_numpy(self.mean.copy()),
            "m2": torch.from_numpy(self._m2.copy()),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restores statistics saved by :meth:`state_dict`; refuses a different feature size."""
        if int(state["size"]) != self.size:
            raise ValueError(f"Normalizer size {state['size']} does not match {self.size}")
        self.eps = float(state["eps"])
        self.clip = float(state["clip"])
        self.count = int(state["count"])
        self.mean = torch.as_tensor(state["mean"], dtype=torch.float64).numpy().copy()
        self._m2 = torch.as_tensor(state["m2"], dtype=torch.float64).numpy().copy()
