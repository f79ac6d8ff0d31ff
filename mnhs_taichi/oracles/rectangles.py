"""The exact any-angle optimum on maps whose obstacles are separate axis-aligned rectangles.

Used by the tests and benchmarks as the independent reference for path quality. A shortest path
among polygonal obstacles bends only at obstacle corners, so the optimum is Dijkstra on the
visibility graph of start, goal and the rectangles' corners. An edge is allowed when the segment
does not enter the open interior of any rectangle: that is the infimum of the lengths of paths that
are free by SPEC's rule (touching blocked), which get within any small offset of the corners.
"""

import heapq
import math

import numpy as np


class NotRectangles(ValueError):
    """The map's obstacles are not separate axis-aligned rectangles."""


def rectangles(free: np.ndarray) -> np.ndarray:
    """(R, 4) float64 (x0, y0, x1, y1) px of the obstacle components, each a full rectangle."""
    import cv2

    blocked = (~np.asarray(free, dtype=bool)).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(blocked, connectivity=8)
    rects = []
    for k in range(1, count):
        x, y, w, h, area = stats[k]
        if area != w * h:
            raise NotRectangles(f"obstacle component {k} at ({x},{y}) is not a rectangle")
        rects.append((x, y, x + w, y + h))
    return np.asarray(rects, dtype=np.float64).reshape(-1, 4)


def _penetrates(a: np.ndarray, b: np.ndarray, rects: np.ndarray) -> bool:
    """Does segment a-b overlap any open rectangle in a stretch of positive length (Liang-Barsky)?"""
    if len(rects) == 0:
        return False
    d = b - a
    t_lo = np.zeros(len(rects))
    t_hi = np.ones(len(rects))
    for axis in (0, 1):
        lo, hi = rects[:, axis], rects[:, axis + 2]
        if d[axis] == 0.0:
            outside = ~((lo < a[axis]) & (a[axis] < hi))
            t_hi = np.where(outside, -1.0, t_hi)
        else:
            t1 = (lo - a[axis]) / d[axis]
            t2 = (hi - a[axis]) / d[axis]
            t_lo = np.maximum(t_lo, np.minimum(t1, t2))
            t_hi = np.minimum(t_hi, np.maximum(t1, t2))
    return bool(np.any(t_hi - t_lo > 1e-12))


def any_angle_optimum(free: np.ndarray, start, goal) -> float:
    """Length px of the shortest any-angle path between points ``start`` and ``goal`` (x, y)."""
    rects = rectangles(free)
    height, width = np.asarray(free).shape
    corners = np.concatenate([rects[:, [0, 1]], rects[:, [2, 1]], rects[:, [0, 3]], rects[:, [2, 3]]])
    inside = (corners[:, 0] > 0) & (corners[:, 0] < width) & (corners[:, 1] > 0) & (corners[:, 1] < height)
    nodes = np.concatenate([np.asarray([start, goal], dtype=np.float64), corners[inside]])
    n = len(nodes)
    best = [math.inf] * n
    best[0] = 0.0
    heap = [(0.0, 0)]
    done = [False] * n
    while heap:
        g, i = heapq.heappop(heap)
        if done[i]:
            continue
        if i == 1:
            return g
        done[i] = True
        for j in range(n):
            if done[j] or j == i:
                continue
            step = math.dist(nodes[i], nodes[j])
            if g + step < best[j] and not _penetrates(nodes[i], nodes[j], rects):
                best[j] = g + step
                heapq.heappush(heap, (best[j], j))
    return math.inf
