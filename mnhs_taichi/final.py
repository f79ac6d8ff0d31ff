"""The final-path choice: which of the EA's paths (or the seed path) is reported.

The kernel is float32; the reported path must pass the float64 reference. So the planner keeps a
pool of its best distinct paths over the run (:class:`PathPool`), and at the end they are checked
best first: the first that passes is the EA's answer. When every kept path fails, every feasible
individual of the last generation is tried in turn, and only then the seed path. A path that fails
is dropped, never repaired; the one chosen is then pulled taut (``refine.py``).
"""

import math
import time

import numpy as np

from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.refine import refine
from mnhs_taichi.sight import Sight

KEPT_PATHS = 16


class PathPool:
    """The best distinct feasible paths px seen since the last :meth:`clear`, and the last generation."""

    def __init__(self):
        self.kept: dict[bytes, tuple[float, np.ndarray]] = {}
        self.last = None

    def clear(self) -> None:
        self.kept.clear()
        self.last = None

    def add(self, paths: list[np.ndarray], lengths: np.ndarray, order: np.ndarray) -> None:
        """One generation: each individual's path (px, exact ends; None when infeasible), its length
        (inf when infeasible) and the ranking."""
        self.last = (paths, lengths, order)
        for p in order[:KEPT_PATHS]:
            if not np.isfinite(lengths[p]):
                break
            self.kept.setdefault(paths[p].tobytes(), (float(lengths[p]), paths[p]))
        if len(self.kept) > 4 * KEPT_PATHS:
            self.kept = dict(sorted(self.kept.items(), key=lambda item: item[1][0])[:KEPT_PATHS])

    def candidates(self) -> list[np.ndarray]:
        """The kept paths, best first, then the rest of the last generation's feasible ones."""
        best = [path for _, path in sorted(self.kept.values(), key=lambda kept: kept[0])]
        if self.last is None:
            return best
        paths, lengths, order = self.last
        return best + [paths[p] for p in order[len(best):] if np.isfinite(lengths[p])]


def final_path(sight: Sight, candidates: list[np.ndarray], tighten: bool, timings: dict,
               ea_count: int, accept=None) -> tuple[np.ndarray | None, float]:
    """The shortest candidate that passes the float64 check, refined when ``tighten``, and the EA's
    own length.

    The first ``ea_count`` candidates are the EA's paths, best first: the first of them that passes
    is the EA's answer (a path the kernel passed but float64 rejects is dropped, never repaired, and
    the next one is tried). The rest (a seed path) are fallbacks. ``timings`` gains "validate" and
    "refine" seconds. ``accept(path)`` is the float64 check (default: line of sight on ``sight.free``).
    """
    if accept is None:
        def accept(path):
            return validate_path(sight.free, path)
    best, ea_length = None, math.nan
    ea_found = False
    for k, path in enumerate(candidates):
        from_ea = k < ea_count
        if from_ea and ea_found:
            continue
        t0 = time.perf_counter()
        valid = accept(path)
        timings["validate"] = timings.get("validate", 0.0) + time.perf_counter() - t0
        if not valid:
            continue
        if from_ea:
            ea_found, ea_length = True, path_length(path)
        if tighten:
            t0 = time.perf_counter()
            path = refine(sight, path)
            timings["refine"] = timings.get("refine", 0.0) + time.perf_counter() - t0
            if not accept(path):
                raise AssertionError("refine() returned a path that fails the float64 check")
        if best is None or path_length(path) < path_length(best):
            best = path
    return best, ea_length
