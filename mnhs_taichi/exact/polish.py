"""The last step of the fused planner's refinement: the exact optimum in a band round its path.

Refinement pulls the EA's path taut, but never past an obstacle to its other side, so the path stays
in the class of homotopy the seed chose. The exact planner on the cells within ``width`` px of that
path (the rest blocked) finds the shortest path that stays in the band, whichever side of each
obstacle inside it that takes; it is reported when it is shorter and passes the problem's float64
check. The band keeps the corner graph small, and the search is the exact planner's
(``corners.shortest_path``), so a band that holds the optimum gives it to 1e-6.

:func:`band_polish` reaches the engine's ``Planner`` through the seam ``mnhs_taichi/polish.py`` (its
default ``polish=``), as the kernels reach it through ``sight.py``.
"""

import cv2
import numpy as np

from mnhs_taichi.exact.corners import CornerGraph, clear_of_corners, shortest_path
from mnhs_taichi.exact.taut import taut_optimum
from mnhs_taichi.geometry import path_length
from mnhs_taichi.runtime import supports_int64
from mnhs_taichi.search.core import SearchInterrupted

_SUBPIXEL = 4   # OpenCV's fixed-point bits for the band's centre line


def band_polish(problem, path: np.ndarray, accept, width: float, should_stop=None) -> np.ndarray:
    """``path`` (K, 2) px on ``problem``, or the exact optimum within ``width`` px of it when that is
    shorter and ``accept(optimum)``. Ends off the half-integer lattice (not a cell centre or a grid
    point), backends without 64-bit integers and a ``should_stop()`` that turns True keep ``path``."""
    path = np.asarray(path, dtype=np.float64)
    ends = path[[0, -1]] * 2.0
    if len(path) < 3 or width <= 0 or not np.array_equal(ends, np.round(ends)) or not supports_int64():
        return path
    # The band's box on the map (outside it everything is blocked): the search runs on that window,
    # shifted by whole cells, so its lengths and ties are those of the whole grid.
    reach = int(np.ceil(width)) + 2
    height, width_px = problem.grown.shape
    low = np.maximum(np.floor(path.min(axis=0)).astype(int) - reach, 0)
    high = np.minimum(np.floor(path.max(axis=0)).astype(int) + reach + 1, [width_px, height])
    shift = low.astype(np.float64)
    local = path - shift
    band = np.zeros((high[1] - low[1], high[0] - low[0]), dtype=np.uint8)
    centre = np.round(local * (1 << _SUBPIXEL) - 0.5 * (1 << _SUBPIXEL)).astype(np.int32)   # cell (x, y)'s centre is (x, y) to OpenCV
    cv2.polylines(band, [centre], False, 1, thickness=2 * int(np.ceil(width)) + 1, lineType=cv2.LINE_8, shift=_SUBPIXEL)
    free = problem.grown[low[1]:high[1], low[0]:high[0]] & (band > 0)
    graph = CornerGraph(free)
    found = taut_optimum(graph, local)   # a band without holes: the path pulled taut is its optimum
    try:
        vertices, length = found if found is not None else shortest_path(
            free, local[0], local[-1], should_stop, graph, under=path_length(path))[:2]
    except SearchInterrupted:
        return path
    if not len(vertices) or length >= path_length(path):
        return path
    optimum = clear_of_corners(graph, vertices, shift=low)
    return optimum if path_length(optimum) < path_length(path) and accept(optimum) else path
