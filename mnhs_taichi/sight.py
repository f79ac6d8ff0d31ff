"""Line of sight behind one protocol: the seam through which the engine (the EA, seeding, refinement)
and so the simulator's re-planners ask whether segments are free. (The exact planner asks another
question, sight between lattice points with touching allowed, of its own kernel, ``kernels/corners.py``.)

A backend answers two questions on one occupancy grid ``free`` (H, W) bool:

- ``pairs(points)``: points (P, N, 2) px -> (P, N, N) float32 segment lengths, ``inf`` where the
  segment i-j of individual p is blocked, 0 on the diagonal (one batch per generation);
- ``segments(a, b)``: a, b (S, 2) px -> (S,) bool, True = free.

:class:`TaichiSight` runs the kernels (Taichi started lazily); :class:`ReferenceSight` runs the
float64 rule of ``geometry`` behind the same protocol: exact, and slow (pure Python per segment).
"""

from collections.abc import Callable
from typing import Protocol

import numpy as np

from mnhs_taichi.geometry import segments_blocked
from mnhs_taichi.maps.grid import clearance
from mnhs_taichi.runtime import ensure_started


class Sight(Protocol):
    """A line-of-sight backend on one grid. ``for_problem(problem)`` (optional) gives the same kind
    of backend, with the same settings, on another problem's grid; ``farthest_chain(points,
    lookahead)`` (optional, :class:`TaichiSight`'s) a whole string pull by ``segments``' answers in
    one call, which refinement uses where a backend has it."""

    free: np.ndarray

    def pairs(self, points: np.ndarray) -> np.ndarray: ...
    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray: ...


def confirmed_chain(sight, points: np.ndarray, lookahead: int | None = None) -> tuple[list[int], int]:
    """The start of a greedy string pull of ``points`` (K, 2) px that the float64 check has passed:
    ``(indices kept, the index it is at)``. From a backend's one-call ``farthest_chain`` (at most
    ``lookahead`` beyond the next), every step up to the first skip ``segments_blocked`` refuses on
    ``sight.free``; ``([0], 0)`` for a backend without one. The caller pulls on from there."""
    pull = getattr(sight, "farthest_chain", None)
    if pull is None:
        return [0], 0
    chain = pull(points, lookahead)
    skips = np.flatnonzero(np.diff(chain) > 1)
    wrong = skips[segments_blocked(sight.free, points[chain[skips]], points[chain[skips + 1]])]
    stop = int(wrong[0]) if len(wrong) else len(chain) - 1
    return chain[:stop + 1].tolist(), int(chain[stop])


def sight_factory(sight=None) -> Callable:
    """The line-of-sight seam: a function ``problem -> backend`` for whatever a caller handed in.

    ``None``: :class:`TaichiSight` on the problem's grown grid with its clearance field. A backend
    (an object with ``pairs``): itself while the grid is its own; on another grid its
    ``for_problem(problem)``, or, for a backend without one, its class called with the grid. A
    callable: a factory ``problem -> backend`` as it is."""
    if sight is None:
        return TaichiSight.for_problem
    if hasattr(sight, "pairs"):
        def reuse(problem):
            if np.array_equal(sight.free, problem.grown):
                return sight
            rebuild = getattr(sight, "for_problem", None)
            return rebuild(problem) if rebuild is not None else type(sight)(problem.grown)

        return reuse
    if callable(sight):
        return sight
    raise TypeError(f"sight must be None, a backend with pairs() and segments(), or a factory, got {sight!r}")


class ReferenceSight:
    """Line of sight by the float64 reference on ``free`` (H, W) bool, True = traversable."""

    def __init__(self, free: np.ndarray):
        self.free = np.ascontiguousarray(free, dtype=bool)

    @classmethod
    def for_problem(cls, problem) -> "ReferenceSight":
        return cls(problem.grown)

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

    @classmethod
    def for_problem(cls, problem) -> "TaichiSight":
        """On the problem's grown grid, skipping open space by the problem's clearance field."""
        return cls(problem.grown, clearance_field=problem.clearance)

    def pairs(self, points: np.ndarray) -> np.ndarray:
        """points float32 (P, N, 2) px -> (P, N, N) float32 lengths, inf where blocked."""
        return self._los.pair_visibility(self.free, points, clearance=self.clearance)

    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a, b (S, 2) px -> (S,) bool, True = free."""
        return self._los.segments_free(self.free, a, b, clearance=self.clearance)

    def farthest_chain(self, points: np.ndarray, lookahead: int | None = None) -> np.ndarray:
        """points (N, 2) px -> the indices (K,) of a greedy string pull: from 0, after each kept point
        the farthest later one in sight (by :meth:`segments`' answers) at most ``lookahead`` beyond
        the next (None: any), else the next one."""
        return self._los.farthest_chain(self.free, points, clearance=self.clearance, lookahead=lookahead)
