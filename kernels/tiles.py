"""The exact planner's corners grouped into square tiles (``corners.py``, ``visibility.py``): a
whole tile is skipped when it lies beyond the bound, behind a shadow, or holds no corner a line from
the node can be tangent at.

This module never starts Taichi.
"""

import numpy as np
import taichi as ti


def tiles(points: np.ndarray, quadrant: np.ndarray, size: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Group doubled ``points`` (N, 2) with their ``quadrant`` (N, 2) into square tiles of ``size``
    doubled units, each tile's corners with sx sy > 0 first, then the start and goal, then sx sy < 0:
    ``(order, tiles)``, ``points[order]`` in that order and ``tiles`` (T, 8) as ``corners.expand`` takes
    them."""
    key = (points[:, 1] // size) * (int(points[:, 0].max()) // size + 1) + points[:, 0] // size
    kind = 1 - np.sign(quadrant[:, 0] * quadrant[:, 1])   # 0: sx sy > 0, 1: start/goal, 2: sx sy < 0
    order = np.lexsort((kind, key))
    key, kind = key[order], kind[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    end = np.r_[first[1:], len(key)]
    counts = np.stack([np.add.reduceat((kind == k).astype(np.int64), first) for k in range(3)], axis=1)
    ordered = points[order]
    boxes = np.stack([np.minimum.reduceat(ordered[:, 0], first), np.minimum.reduceat(ordered[:, 1], first),
                      np.maximum.reduceat(ordered[:, 0], first), np.maximum.reduceat(ordered[:, 1], first),
                      first, first + counts[:, 0], first + counts[:, 0] + counts[:, 1], end], axis=1)
    return order, np.ascontiguousarray(boxes, dtype=np.int64)


@ti.func
def box_gap(x: ti.f64, y: ti.f64, x0: ti.f64, y0: ti.f64, x1: ti.f64, y1: ti.f64) -> ti.f64:
    dx = ti.max(ti.max(x0 - x, x - x1), 0.0)
    dy = ti.max(ti.max(y0 - y, y - y1), 0.0)
    return ti.sqrt(dx * dx + dy * dy)


@ti.func
def tile_span(tiles: ti.types.ndarray(dtype=ti.i64, ndim=2), t: ti.i32, vx: ti.i64, vy: ti.i64):
    """The nodes of tile t that a line from the doubled point (vx, vy) can be tangent at, as an index
    range [lo, hi), and the sign of dx dy over the whole tile (0 where it changes in the tile).

    Tangent at c needs dx dy sx sy <= 0: a box wholly in one open quadrant of the point keeps one kind
    of corner only. A tile's nodes are [first, split) with sx sy > 0, [split, mixed) the start and
    goal, [mixed, end) with sx sy < 0 (:func:`tiles`)."""
    lo = tiles[t, 4]
    hi = tiles[t, 7]
    sign = 0
    if (tiles[t, 0] > vx and tiles[t, 1] > vy) or (tiles[t, 2] < vx and tiles[t, 3] < vy):
        lo = tiles[t, 5]   # dx dy > 0 all over the box: sx sy < 0 only (and the start and goal)
        sign = 1
    elif (tiles[t, 0] > vx and tiles[t, 3] < vy) or (tiles[t, 2] < vx and tiles[t, 1] > vy):
        hi = tiles[t, 6]   # dx dy < 0: sx sy > 0 only (and the start and goal)
        sign = -1
    return lo, hi, sign
