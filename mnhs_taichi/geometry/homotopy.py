"""Are two paths between the same endpoints in the same homotopy class of the free space?

They are when the closed loop made of the first path and the second one reversed winds around no
obstacle. The obstacles are the 8-connected components of the blocked cells: under the corner rule
no path passes where two cells touch at a corner, so such cells are one obstacle. A path never
enters a blocked cell, so the loop's winding number is the same at every cell of a component, and
one cell centre a component is enough. Components on the map's border are skipped: a loop inside
the map cannot go round them.
"""

import cv2
import numpy as np


def obstacle_points(free: np.ndarray) -> np.ndarray:
    """(K, 2) float64: one cell centre (x, y) of every obstacle not on the map's border."""
    blocked = (~np.asarray(free, dtype=bool)).astype(np.uint8)
    _, labels = cv2.connectedComponents(blocked, connectivity=8)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    flat = labels.ravel()
    ids, first = np.unique(flat, return_index=True)
    keep = (ids > 0) & ~np.isin(ids, border[border > 0])
    rows, cols = np.divmod(first[keep], labels.shape[1])
    return np.stack([cols + 0.5, rows + 0.5], axis=1).astype(np.float64)


def winding(loop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(K,) int: the winding number of the closed polyline ``loop`` (N, 2) around each point."""
    a = loop[:, None, :]
    b = np.roll(loop, -1, axis=0)[:, None, :]
    p = points[None, :, :]
    cross = (b[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1]) - (p[..., 0] - a[..., 0]) * (b[..., 1] - a[..., 1])
    up = (a[..., 1] <= p[..., 1]) & (b[..., 1] > p[..., 1]) & (cross > 0)
    down = (a[..., 1] > p[..., 1]) & (b[..., 1] <= p[..., 1]) & (cross < 0)
    return (up.sum(axis=0) - down.sum(axis=0)).astype(np.int64)


def same_class(first: np.ndarray, second: np.ndarray, free: np.ndarray, points: np.ndarray | None = None) -> bool:
    """Do the paths ``first`` and ``second`` ((N, 2) px, the same endpoints) go round every obstacle
    on the same side? ``points``: :func:`obstacle_points` of ``free``, when it is already known."""
    first, second = np.asarray(first, dtype=np.float64), np.asarray(second, dtype=np.float64)
    if not (np.allclose(first[0], second[0]) and np.allclose(first[-1], second[-1])):
        raise ValueError("the two paths must share their endpoints")
    points = obstacle_points(free) if points is None else points
    if len(points) == 0:
        return True
    loop = np.concatenate([first, second[::-1][1:-1]])
    return not winding(loop, points).any()
