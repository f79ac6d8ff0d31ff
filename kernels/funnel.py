"""The funnel algorithm of ``mnhs_taichi/exact/funnel.py`` as one serial kernel (native code on the
CPU backend): the same steps on the same integers, so the same bends.

Portal i is ``(left[i], right[i])``, doubled lattice points; portal 0 is the start twice and the
last the goal twice. 64-bit integers, as the exact planner's other kernels (``corners.py``). This
module never starts Taichi.
"""

import numpy as np
import taichi as ti


@ti.func
def _cross(ox: ti.i64, oy: ti.i64, ax: ti.i64, ay: ti.i64, bx: ti.i64, by: ti.i64) -> ti.i64:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@ti.kernel
def _kernel_funnel(left: ti.types.ndarray(dtype=ti.i64, ndim=2), right: ti.types.ndarray(dtype=ti.i64, ndim=2),
                   path: ti.types.ndarray(dtype=ti.i64, ndim=2), count: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    ti.loop_config(serialize=True)
    for _ in range(1):
        n = left.shape[0]
        ax = left[0, 0]
        ay = left[0, 1]
        lx, ly, rx, ry = ax, ay, ax, ay
        li = 0
        ri = 0
        path[0, 0] = ax
        path[0, 1] = ay
        k = 1
        i = 1
        while i < n:
            bend = 0   # 1: at the left side, 2: at the right side
            if _cross(ax, ay, rx, ry, right[i, 0], right[i, 1]) >= 0:   # the right side closes in (or holds)
                if (ax == rx and ay == ry) or _cross(ax, ay, lx, ly, right[i, 0], right[i, 1]) < 0:
                    rx = right[i, 0]
                    ry = right[i, 1]
                    ri = i
                else:
                    bend = 1
            if bend == 0 and _cross(ax, ay, lx, ly, left[i, 0], left[i, 1]) <= 0:   # the left side closes in
                if (ax == lx and ay == ly) or _cross(ax, ay, rx, ry, left[i, 0], left[i, 1]) > 0:
                    lx = left[i, 0]
                    ly = left[i, 1]
                    li = i
                else:
                    bend = 2
            if bend == 0:
                i += 1
            else:
                at = li
                if bend == 1:
                    ax, ay = lx, ly
                else:
                    ax, ay = rx, ry
                    at = ri
                path[k, 0] = ax
                path[k, 1] = ay
                k += 1
                lx, ly, rx, ry = ax, ay, ax, ay
                li = at
                ri = at
                i = at + 1
        path[k, 0] = left[n - 1, 0]
        path[k, 1] = left[n - 1, 1]
        count[0] = k + 1


def funnel(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The funnel's vertices (K, 2) int64 through the portals ``(left[i], right[i])`` (N, 2) int64,
    the first and the last each one point twice; repeats and points on a line going on left in."""
    left = np.ascontiguousarray(left, dtype=np.int64)
    right = np.ascontiguousarray(right, dtype=np.int64)
    path = np.zeros((len(left) + 1, 2), dtype=np.int64)
    count = np.zeros(1, dtype=np.int32)
    _kernel_funnel(left, right, path, count)
    return path[:int(count[0])]
