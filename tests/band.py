"""SPEC's eps contract, decided independently of both line-of-sight implementations.

A segment *must be blocked* when it meets an obstacle square shrunk by eps, and *must be free* when
it misses every obstacle square grown by eps (then it is more than eps away from all of them).
Cells outside the map count as obstacles; a box test (Liang-Barsky) against every obstacle square.
"""

import numpy as np
from references import axis_interval

EPS = 1e-3


def _obstacle_boxes(free: np.ndarray) -> np.ndarray:
    height, width = free.shape
    rows, cols = np.nonzero(~free)
    boxes = [np.stack([cols, rows, cols + 1, rows + 1], axis=1).astype(np.float64)]
    big = 1e7  # the outside of the map as four huge boxes
    boxes.append(np.array([[-big, -big, 0, big], [width, -big, big, big], [-big, -big, big, 0],
                           [-big, height, big, big]], dtype=np.float64))
    return np.concatenate(boxes)


def _meets(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(S,) does closed segment a[s]-b[s] meet any closed box (x0, y0, x1, y1)?"""
    out = np.zeros(len(a), dtype=bool)
    for start in range(0, len(a), 256):
        pa, pb = a[start:start + 256, None, :], b[start:start + 256, None, :]
        d = pb - pa
        t_lo = np.zeros((pa.shape[0], len(boxes)))
        t_hi = np.ones((pa.shape[0], len(boxes)))
        for axis in (0, 1):
            low, high = axis_interval(pa[..., axis], d[..., axis], boxes[None, :, axis], boxes[None, :, axis + 2])
            t_lo, t_hi = np.maximum(t_lo, low), np.minimum(t_hi, high)
        out[start:start + 256] = (t_lo <= t_hi).any(axis=1)
    return out


def contract(free: np.ndarray, a, b, eps: float = EPS) -> tuple[np.ndarray, np.ndarray]:
    """(must_block, must_free) for segments a, b (S, 2), both (S,) bool."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    boxes = _obstacle_boxes(free)
    shrunk = boxes + np.array([eps, eps, -eps, -eps])
    grown = boxes + np.array([-eps, -eps, eps, eps])
    return _meets(a, b, shrunk), ~_meets(a, b, grown)
