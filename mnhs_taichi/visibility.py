"""Kernel adapter: the line-of-sight kernels on one map behind the :class:`~mnhs_taichi.sight.Sight`
protocol, with Taichi started lazily.

:class:`TaichiSight` prepares a map once (the grid as uint8 without a copy, and its clearance field
for skipping open space) and then answers any number of kernel calls on it.
"""

import numpy as np

from mnhs_taichi.grid import clearance
from mnhs_taichi.runtime import ensure_started


class TaichiSight:
    """Line of sight on the grid ``free`` (H, W) bool, True = traversable, by the Taichi kernels."""

    def __init__(self, free: np.ndarray, clearance_field: np.ndarray | None = None):
        """``clearance_field``: a lower bound of ``grid.clearance(free)`` the caller has cheaper (a
        simulator that redraws only what moved); the walk skips less where it is lower."""
        ensure_started()
        from kernels import los

        self._los = los
        self.free = np.ascontiguousarray(free, dtype=bool)
        self.clearance = clearance(self.free) if clearance_field is None else np.ascontiguousarray(
            clearance_field, dtype=np.float32)

    def pairs(self, points: np.ndarray) -> np.ndarray:
        """points float32 (P, N, 2) px -> (P, N, N) float32 lengths, inf where blocked."""
        return self._los.pair_visibility(self.free, points, clearance=self.clearance)

    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a, b (S, 2) px -> (S,) bool, True = free."""
        return self._los.segments_free(self.free, a, b, clearance=self.clearance)
