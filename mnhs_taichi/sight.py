"""The line-of-sight protocol the planner plugs in, and its float64 reference implementation.

A backend answers two questions on one occupancy grid ``free`` (H, W) bool:

- ``pairs(points)``: points (P, N, 2) px -> (P, N, N) float32 segment lengths, ``inf`` where the
  segment i-j of individual p is blocked, 0 on the diagonal (one batch per generation);
- ``segments(a, b)``: a, b (S, 2) px -> (S,) bool, True = free.

:class:`~mnhs_taichi.visibility.TaichiSight` runs the kernels; :class:`ReferenceSight` runs the
float64 rule of ``geometry.py`` behind the same protocol: exact, and slow (pure Python per segment).
"""

from typing import Protocol

import numpy as np

from mnhs_taichi.geometry import segments_blocked


class Sight(Protocol):
    free: np.ndarray

    def pairs(self, points: np.ndarray) -> np.ndarray: ...
    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray: ...


class ReferenceSight:
    """Line of sight by the float64 reference on ``free`` (H, W) bool, True = traversable."""

    def __init__(self, free: np.ndarray):
        self.free = np.ascontiguousarray(free, dtype=bool)

    def pairs(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=np.float32)
        count, n = points.shape[:2]
        adj = np.zeros((count, n, n), dtype=np.float32)
        exact = points.astype(np.float64)
        i, j = np.triu_indices(n, 1)
        for p in range(count):
            a, b = exact[p, i], exact[p, j]
            free = ~segments_blocked(self.free, a, b)
            length = np.where(free, np.hypot(*(b - a).T), np.inf).astype(np.float32)
            adj[p, i, j] = adj[p, j, i] = length
        return adj

    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return ~segments_blocked(self.free, a, b)
