"""A polyline (K, 2) px read by arc length: the arc length at each vertex, and the points at given
arc lengths (straight between vertices); the segment nearest to a point."""

import numpy as np


def arc_lengths(polyline: np.ndarray) -> np.ndarray:
    """(K,) float64: the arc length px at each vertex, 0 at the first."""
    steps = np.hypot(*np.diff(np.asarray(polyline, dtype=np.float64), axis=0).T)
    return np.concatenate([[0.0], np.cumsum(steps)])


def points_at(polyline: np.ndarray, distances, along: np.ndarray | None = None) -> np.ndarray:
    """(..., 2) px: the points at arc lengths ``distances`` (clamped to the ends); ``along``: the
    polyline's :func:`arc_lengths` where the caller has them."""
    along = arc_lengths(polyline) if along is None else along
    return np.stack([np.interp(distances, along, polyline[:, 0]), np.interp(distances, along, polyline[:, 1])],
                    axis=-1)


def nearest_segment(polyline: np.ndarray, point) -> tuple[int, float]:
    """``(i, gap)``: the segment ``polyline[i]``-``polyline[i + 1]`` that passes nearest to ``point``
    (x, y) px (the first of equals), and its distance px. Needs two vertices or more."""
    i, gap = nearest_segments(polyline, np.reshape(point, (1, 2)))
    return int(i[0]), float(gap[0])


def nearest_segments(polyline: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`nearest_segment` for each of ``points`` (P, 2) at once: (P,) int and (P,) float64."""
    a, d = polyline[:-1], np.diff(polyline, axis=0)
    points = np.asarray(points, dtype=np.float64)
    x, y = points[:, 0, None], points[:, 1, None]
    along = (x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]
    t = np.clip(along / np.maximum(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1], 1e-12), 0.0, 1.0)
    gap = np.hypot(a[:, 0] + t * d[:, 0] - x, a[:, 1] + t * d[:, 1] - y)
    i = np.argmin(gap, axis=1)
    return i, gap[np.arange(len(gap)), i]
