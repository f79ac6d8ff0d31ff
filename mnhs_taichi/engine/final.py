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
from mnhs_taichi.engine.refine import refine
from mnhs_taichi.sight import Sight

KEPT_PATHS = 16


class PathPool:
    """The best distinct feasible paths px seen since the last :meth:`clear`, and the last generation.

    ``exact(p)`` turns individual p's vertex path into px with the exact source and goal; it is
    called for the kept paths when they are added, and for the last generation's only when
    :meth:`candidates` gets that far."""

    def __init__(self):
        self.kept: dict[bytes, tuple[float, np.ndarray]] = {}
        self.last = None

    def clear(self) -> None:
        self.kept.clear()
        self.last = None

    def add(self, exact, lengths: np.ndarray, order: np.ndarray) -> None:
        """One generation: ``exact`` (individual -> path px), lengths (inf = infeasible), ranking."""
        self.last = (exact, lengths, order)
        for p in order[:KEPT_PATHS]:
            if not np.isfinite(lengths[p]):
                break
            path = exact(p)
            self.kept.setdefault(path.tobytes(), (float(lengths[p]), path))
        if len(self.kept) > 4 * KEPT_PATHS:
            self.kept = dict(sorted(self.kept.items(), key=lambda item: item[1][0])[:KEPT_PATHS])

    def candidates(self):
        """The kept paths, best first, then (lazily) every feasible path of the last generation (its
        best may have been pruned from the pool; a repeat is checked again only if all before failed)."""
        yield from (path for _, path in sorted(self.kept.values(), key=lambda kept: kept[0]))
        if self.last is not None:
            exact, lengths, order = self.last
            yield from (exact(p) for p in order if np.isfinite(lengths[p]))


def final_path(sight: Sight, ea_paths, fallbacks: list[np.ndarray], tighten: bool, timings: dict,
               accept=None, polish=None) -> tuple[np.ndarray | None, float]:
    """The path to report and the EA's own length (nan when none of its paths passes).

    ``ea_paths`` (best first, may be lazy) are checked in turn until one passes the float64 check
    ``accept(path)`` (default: line of sight on ``sight.free``): that one is the EA's answer, and
    the rest are never made. Each passing candidate, the EA's and the ``fallbacks`` (a seed path),
    is pulled taut when ``tighten``, and the shortest is reported; with ``tighten`` and a
    ``polish(path, accept)``, that shortest is handed to it first, which may return a shorter path
    that ``accept`` has passed. ``timings`` gains "validate" and "refine" seconds.
    """
    if accept is None:
        def accept(path):
            return validate_path(sight.free, path)

    def passes(path) -> bool:
        t0 = time.perf_counter()
        ok = accept(path)
        timings["validate"] = timings.get("validate", 0.0) + time.perf_counter() - t0
        return ok

    ea_path = next((path for path in ea_paths if passes(path)), None)
    ea_length = math.nan if ea_path is None else path_length(ea_path)
    candidates = ([] if ea_path is None else [ea_path]) + [f for f in fallbacks if passes(f)]
    if not candidates or not tighten:
        return min(candidates, key=path_length, default=None), ea_length
    t0 = time.perf_counter()
    best = min((refine(sight, path, accept=accept) for path in candidates), key=path_length)
    if polish is not None:   # the shortest only: the polish looks round it for a shorter one
        best = polish(best, accept)
    timings["refine"] = timings.get("refine", 0.0) + time.perf_counter() - t0
    return best, ea_length
