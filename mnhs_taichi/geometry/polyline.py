"""A polyline (K, 2) px read by arc length: the arc length at each vertex, and the points at given
arc lengths (straight between vertices)."""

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
