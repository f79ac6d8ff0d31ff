"""Pixels and metres: the image frame (x right, y down, px, from the top-left corner) and a ROS map
frame (x right, y up, m, ``origin`` = the image's lower-left corner), for an image ``height`` px tall.

A point (x_px, y_px) is at x = ox + x_px r, y = oy + (height - y_px) r, so cell (col, row) has its
centre at x = ox + (col + 0.5) r, y = oy + (height - row - 0.5) r (SPEC, "Robot maps").
"""

import numpy as np


def px_to_world(points, resolution: float, origin, height: int) -> np.ndarray:
    """(K, 2) px -> (K, 2) m in the map frame."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ox, oy = origin
    return np.stack([ox + points[:, 0] * resolution, oy + (height - points[:, 1]) * resolution], axis=1)


def world_to_px(points, resolution: float, origin, height: int) -> np.ndarray:
    """(K, 2) m in the map frame -> (K, 2) px."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ox, oy = origin
    return np.stack([(points[:, 0] - ox) / resolution, height - (points[:, 1] - oy) / resolution], axis=1)


def cell_at(point_px) -> tuple[int, int]:
    """The cell (col, row) whose square holds the point (x, y) px."""
    x, y = np.floor(np.asarray(point_px, dtype=np.float64).reshape(2)).astype(int)
    return int(x), int(y)
