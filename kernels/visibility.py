"""A map's sparse visibility graph, built once, and the exact planner's A* on it in one serial
launch (``mnhs_taichi/exact/visibility.py``).

The graph joins two convex corners when they see each other by the exact rule of ``corners.py``
and the line between them is tangent at both (Oh and Leong's sparse visibility graph): an optimal
path bends only at corners it is tangent to, so no other edge is on one. The start and the goal are
joined to the corners they see, tangent at the corner, per query (:func:`pairs` with the point as
its source).

Coordinates, the tiles and the corner kinds are those of ``corners.py``; 64-bit integers, as there.
This module never starts Taichi.
"""

import numpy as np
import taichi as ti

from kernels.corners import func_sight, probes_free
from kernels.tiles import box_gap, tile_span
from kernels.shadows import BINS, box_hidden, fill, point_hidden

CHUNK = 2048        # sources per launch of the build
CAPACITY = 1 << 22  # pairs one launch may return before it is run again with room for all


@ti.kernel
def _kernel_pairs(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), clearance: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  nodes: ti.types.ndarray(dtype=ti.i64, ndim=2), tiles: ti.types.ndarray(dtype=ti.i64, ndim=2),
                  sources: ti.types.ndarray(dtype=ti.i64, ndim=2), shadow: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  pairs: ti.types.ndarray(dtype=ti.i32, ndim=2), count: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    # sources[k] = (x, y, sx, sy, first): a doubled point, the direction to its obstacle cell ((0, 0)
    # for a start or goal) and the first node it may pair with (pairs of corners are found once, from
    # the lower index). Pair m is (k, c) = pairs[m]; count[0] counts them, kept or not.
    n_tiles = tiles.shape[0]
    for k in range(sources.shape[0]):
        fill(grid, shadow, k, sources[k, 0], sources[k, 1])
    for kt in range(sources.shape[0] * n_tiles):
        k = kt // n_tiles
        t = kt % n_tiles
        vx = sources[k, 0]
        vy = sources[k, 1]
        own = sources[k, 2] * sources[k, 3]
        lo, hi, sign = tile_span(tiles, t, vx, vy)
        lo = ti.max(lo, sources[k, 4])
        # Tangent at the source too: dx dy sx sy <= 0 at its end of the line.
        if lo < hi and sign * own <= 0:  # noqa: SIM102
            gap = box_gap(ti.cast(vx, ti.f64), ti.cast(vy, ti.f64), ti.cast(tiles[t, 0], ti.f64),
                          ti.cast(tiles[t, 1], ti.f64), ti.cast(tiles[t, 2], ti.f64), ti.cast(tiles[t, 3], ti.f64))
            if box_hidden(shadow, k, vx, vy, tiles[t, 0], tiles[t, 1], tiles[t, 2], tiles[t, 3], gap) == 0:
                for c in range(ti.cast(lo, ti.i32), ti.cast(hi, ti.i32)):
                    dx = nodes[c, 0] - vx
                    dy = nodes[c, 1] - vy
                    ok = (dx != 0 or dy != 0) and dx * dy * nodes[c, 2] * nodes[c, 3] <= 0 and dx * dy * own <= 0
                    if ok:  # noqa: SIM102
                        if point_hidden(shadow, k, dx, dy) == 0 and probes_free(grid, vx, vy, nodes[c, 0], nodes[c, 1]) == 1:  # noqa: SIM102
                            if func_sight(grid, clearance, vx, vy, nodes[c, 0], nodes[c, 1]) == 1:
                                m = ti.atomic_add(count[0], 1)
                                if m < pairs.shape[0]:
                                    pairs[m, 0] = k
                                    pairs[m, 1] = c


def pairs(grid, clearance, nodes, tiles, sources) -> np.ndarray:
    """(P, 2) int32 (source row, node) for every node that source (x, y, sx, sy, first) sees with
    the line tangent at both ends, node >= first; sorted."""
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    shadow = np.empty((len(sources), BINS))
    room = max(1, min(CAPACITY, len(sources) * len(nodes)))
    while True:
        found = np.zeros((room, 2), dtype=np.int32)
        count = np.zeros(1, dtype=np.int32)
        _kernel_pairs(grid, clearance, nodes, tiles, sources, shadow, found, count)
        if count[0] <= room:
            found = found[:count[0]]
            return found[np.lexsort((found[:, 1], found[:, 0]))]
        room = int(count[0])


@ti.func
def _before(key: ti.types.ndarray(dtype=ti.f64, ndim=1), a: ti.i32, b: ti.i32) -> ti.i32:
    return ti.cast(key[a] < key[b] or (key[a] == key[b] and a < b), ti.i32)


@ti.func
def _sift_up(heap: ti.types.ndarray(dtype=ti.i32, ndim=1), where: ti.types.ndarray(dtype=ti.i32, ndim=1),
             key: ti.types.ndarray(dtype=ti.f64, ndim=1), i: ti.i32):
    node = heap[i]
    while i > 0 and _before(key, node, heap[(i - 1) // 2]) == 1:
        up = heap[(i - 1) // 2]
        heap[i] = up
        where[up] = i
        i = (i - 1) // 2
    heap[i] = node
    where[node] = i


@ti.kernel
def _kernel_search(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), clearance: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   xy: ti.types.ndarray(dtype=ti.i64, ndim=2), offsets: ti.types.ndarray(dtype=ti.i32, ndim=1),
                   targets: ti.types.ndarray(dtype=ti.i32, ndim=1), starts: ti.types.ndarray(dtype=ti.i32, ndim=1),
                   to_goal: ti.types.ndarray(dtype=ti.u8, ndim=1), g: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   parent: ti.types.ndarray(dtype=ti.i32, ndim=1), key: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   heap: ti.types.ndarray(dtype=ti.i32, ndim=1), where: ti.types.ndarray(dtype=ti.i32, ndim=1),
                   out: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    # xy[c] = (x, y, sx, sy) for the N corners, then the start (N) and the goal (N + 1); the corners'
    # edges are targets[offsets[c]:offsets[c + 1]], the start's ``starts``, and corner c sees the goal
    # tangentially where to_goal[c] = 1. g inf and parent -1 on entry, where -1 (not in the heap).
    # out = (found, expanded). A goal in sight of the start is the answer at once.
    ti.loop_config(serialize=True)
    for _ in range(1):
        n = offsets.shape[0] - 1
        start = n
        goal = n + 1
        gx = ti.cast(xy[goal, 0], ti.f64)
        gy = ti.cast(xy[goal, 1], ti.f64)
        g[start] = 0.0
        key[start] = 0.5 * ti.sqrt((ti.cast(xy[start, 0], ti.f64) - gx) ** 2 + (ti.cast(xy[start, 1], ti.f64) - gy) ** 2)
        heap[0] = start
        where[start] = 0
        size = 1
        found = 0
        expanded = 0
        if func_sight(grid, clearance, xy[start, 0], xy[start, 1], xy[goal, 0], xy[goal, 1]) == 1:
            g[goal] = key[start]
            parent[goal] = start
            found = 1
        while size > 0 and found == 0:
            v = heap[0]
            where[v] = -1
            size -= 1
            if size > 0:   # the last entry to the root, sifted down
                last = heap[size]
                i = 0
                while 2 * i + 1 < size:
                    child = 2 * i + 1
                    if child + 1 < size and _before(key, heap[child + 1], heap[child]) == 1:
                        child += 1
                    if _before(key, heap[child], last) == 1:
                        heap[i] = heap[child]
                        where[heap[i]] = i
                        i = child
                    else:
                        break
                heap[i] = last
                where[last] = i
            if v == goal:
                found = 1
            else:
                expanded += 1
                vx = xy[v, 0]
                vy = xy[v, 1]
                ax = ti.cast(0, ti.i64)
                ay = ti.cast(0, ti.i64)
                if parent[v] >= 0:
                    ax = vx - xy[parent[v], 0]
                    ay = vy - xy[parent[v], 1]
                side = ax * xy[v, 3] - ay * xy[v, 2]   # which side of the arrival its obstacle is on
                lo = 0
                hi = starts.shape[0]
                if v != start:
                    lo = offsets[v]
                    hi = offsets[v + 1]
                extra = 0
                if v != start and to_goal[v] == 1:
                    extra = 1
                for e in range(hi - lo + extra):
                    c = goal
                    if e < hi - lo:
                        c = targets[lo + e]
                        if v == start:
                            c = starts[e]
                    dx = xy[c, 0] - vx
                    dy = xy[c, 1] - vy
                    # Taut at v: the path turns around v's obstacle cell (the start has no arrival).
                    if ax == 0 and ay == 0 or (ax * dy - ay * dx) * side > 0:
                        g_new = g[v] + 0.5 * ti.sqrt(ti.cast(dx * dx + dy * dy, ti.f64))
                        if g_new < g[c]:
                            g[c] = g_new
                            parent[c] = v
                            key[c] = g_new + 0.5 * ti.sqrt((ti.cast(xy[c, 0], ti.f64) - gx) ** 2
                                                           + (ti.cast(xy[c, 1], ti.f64) - gy) ** 2)
                            if where[c] < 0:
                                heap[size] = c
                                size += 1
                                _sift_up(heap, where, key, size - 1)
                            else:
                                _sift_up(heap, where, key, where[c])
        out[0] = found
        out[1] = expanded


def search(grid, clearance, xy, offsets, targets, starts, to_goal, g, parent, key, heap, where) -> tuple[bool, int]:
    """A* from node N to node N + 1 (``_kernel_search``) on the padded ``grid`` and its ``clearance``;
    ``g``, ``parent`` and ``where`` are reset here. Returns (found, expanded)."""
    g.fill(np.inf)
    parent.fill(-1)
    where.fill(-1)
    out = np.zeros(2, dtype=np.int32)
    _kernel_search(grid, clearance, xy, offsets, targets, starts, to_goal, g, parent, key, heap, where, out)
    return bool(out[0]), int(out[1])
