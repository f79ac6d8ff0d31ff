"""Line of sight on an occupancy grid, as Taichi kernels (SPEC, "Geometry").

``pair_visibility`` checks every point pair of every individual of an EA population in one kernel
launch, parallel over the flattened (individual, pair) index; ``segments_free`` checks a batch of
segments. Both walk the cells a segment meets exactly, strip by strip along its major axis (the
float64 reference in ``mnhs_taichi/geometry/lines.py`` is the same walk): touching an obstacle square
counts as blocked, so diagonal corner gaps are closed; nothing is sampled.

Precision (float32): each segment is moved to local coordinates relative to the integer cell of its
first endpoint, which is exact, and the minor coordinate at a strip edge is interpolated from the
nearer endpoint. The error then stays a few ulps of the segment's length, under 1e-3 px (SPEC's eps)
on maps up to 4000 x 4000 px and beyond.

Data are passed as ndarray arguments, so a new population size P or point count N does not
recompile. This module never starts Taichi: call ``mnhs_taichi.init()`` (or ``ti.init``) first.
"""

import numpy as np
import taichi as ti


@ti.func
def _func_minor_at(u: ti.f32, ua: ti.f32, va: ti.f32, ub: ti.f32, vb: ti.f32, slope: ti.f32) -> ti.f32:
    v = vb + (u - ub) * slope
    if ti.abs(u - ua) <= ti.abs(u - ub):
        v = va + (u - ua) * slope
    return v


@ti.func
def _func_segment_free(free: ti.types.ndarray(dtype=ti.u8, ndim=2),
                       clearance: ti.types.ndarray(dtype=ti.f32, ndim=2), skip: ti.i32,
                       ax: ti.f32, ay: ti.f32, bx: ti.f32, by: ti.f32) -> ti.i32:
    height = free.shape[0]
    width = free.shape[1]
    w = ti.cast(width, ti.f32)
    h = ti.cast(height, ti.f32)
    ok = 1
    # An endpoint on or beyond the map's border touches the outside, which is obstacle; NaN fails too.
    if not (ax > 0.0 and ax < w and bx > 0.0 and bx < w and ay > 0.0 and ay < h and by > 0.0 and by < h):
        ok = 0
    else:
        ox = ti.floor(ax)
        oy = ti.floor(ay)
        lax = ax - ox
        lay = ay - oy
        lbx = bx - ox
        lby = by - oy
        x_major = ti.abs(lbx - lax) >= ti.abs(lby - lay)
        ua = ti.select(x_major, lax, lay)
        va = ti.select(x_major, lay, lax)
        ub = ti.select(x_major, lbx, lby)
        vb = ti.select(x_major, lby, lbx)
        origin_u = ti.cast(ti.select(x_major, ox, oy), ti.i32)
        origin_v = ti.cast(ti.select(x_major, oy, ox), ti.i32)
        slope = ti.cast(0.0, ti.f32)
        if ub != ua:
            slope = (vb - va) / (ub - ua)
        # Arc length per strip; strips whose points all lie inside the clearance disc of a checked
        # cell are free and skipped (cell centre to segment <= 0.71, obstacle square >= C - 0.71).
        arc = ti.sqrt(1.0 + slope * slope)
        u_lo = ti.min(ua, ub)
        u_hi = ti.max(ua, ub)
        strip = ti.cast(ti.ceil(u_lo), ti.i32) - 1
        last_strip = ti.cast(ti.floor(u_hi), ti.i32)
        v0 = _func_minor_at(u_lo, ua, va, ub, vb, slope)
        while strip <= last_strip and ok == 1:
            s = ti.cast(strip, ti.f32)
            v1 = _func_minor_at(ti.min(s + 1.0, u_hi), ua, va, ub, vb, slope)
            first = ti.cast(ti.ceil(ti.min(v0, v1)), ti.i32) - 1
            last = ti.cast(ti.floor(ti.max(v0, v1)), ti.i32)
            room = ti.cast(1.0e9, ti.f32)
            for minor in range(first, last + 1):
                row = ti.select(x_major, minor + origin_v, strip + origin_u)
                col = ti.select(x_major, strip + origin_u, minor + origin_v)
                if row < 0 or row >= height or col < 0 or col >= width:
                    ok = 0
                    break
                if free[row, col] == 0:
                    ok = 0
                    break
                if skip == 1:
                    room = ti.min(room, clearance[row, col])
            jump = 0
            if skip == 1:
                jump = ti.max(0, ti.cast(ti.floor((room - 1.5) / arc), ti.i32) - 1)
            strip += 1 + jump
            v0 = v1  # the next strip starts where this one ended (u = s + 1 >= u_lo)
            if jump > 0:
                v0 = _func_minor_at(ti.cast(strip, ti.f32), ua, va, ub, vb, slope)
    return ok


@ti.kernel
def _kernel_pair_visibility(free: ti.types.ndarray(dtype=ti.u8, ndim=2),
                            clearance: ti.types.ndarray(dtype=ti.f32, ndim=2), skip: ti.i32,
                            points: ti.types.ndarray(dtype=ti.f32, ndim=3),
                            adj: ti.types.ndarray(dtype=ti.f32, ndim=3)):
    n = points.shape[1]
    for k in range(points.shape[0] * n * n):
        p = k // (n * n)
        i = (k // n) % n
        j = k % n
        if i == j:
            adj[p, i, i] = 0.0
        elif i < j:
            ax = points[p, i, 0]
            ay = points[p, i, 1]
            bx = points[p, j, 0]
            by = points[p, j, 1]
            length = ti.math.inf
            if _func_segment_free(free, clearance, skip, ax, ay, bx, by) == 1:
                length = ti.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
            adj[p, i, j] = length
            adj[p, j, i] = length


@ti.kernel
def _kernel_segments_free(free: ti.types.ndarray(dtype=ti.u8, ndim=2),
                          clearance: ti.types.ndarray(dtype=ti.f32, ndim=2), skip: ti.i32,
                          a: ti.types.ndarray(dtype=ti.f32, ndim=2),
                          b: ti.types.ndarray(dtype=ti.f32, ndim=2),
                          out: ti.types.ndarray(dtype=ti.u8, ndim=1)):
    for s in range(a.shape[0]):
        out[s] = ti.cast(_func_segment_free(free, clearance, skip, a[s, 0], a[s, 1], b[s, 0], b[s, 1]), ti.u8)


@ti.kernel
def _kernel_farthest_chain(free: ti.types.ndarray(dtype=ti.u8, ndim=2),
                           clearance: ti.types.ndarray(dtype=ti.f32, ndim=2), skip: ti.i32,
                           points: ti.types.ndarray(dtype=ti.f32, ndim=2),
                           chain: ti.types.ndarray(dtype=ti.i32, ndim=1), lookahead: ti.i32) -> ti.i32:
    # One thread: from each kept point the farthest later point in sight at most lookahead + 1 on
    # (looked for from the farthest back, so the first free segment found ends the look), the next
    # point where none is.
    ti.loop_config(serialize=True)
    count = 1
    for _ in range(1):
        last = points.shape[0] - 1
        anchor = 0
        chain[0] = 0
        while anchor < last:
            reach = anchor + 1
            j = ti.min(last, anchor + 1 + lookahead)
            while j > anchor + 1:
                if _func_segment_free(free, clearance, skip, points[anchor, 0], points[anchor, 1],
                                      points[j, 0], points[j, 1]) == 1:
                    reach = j
                    j = anchor   # found: stop looking
                j -= 1
            chain[count] = reach
            count += 1
            anchor = reach
    return count


def _require_runtime() -> None:
    if ti.lang.impl.get_runtime().prog is None:
        raise RuntimeError("Taichi is not started: call mnhs_taichi.init(arch=...) before the kernels")


_NO_CLEARANCE = np.zeros((1, 1), dtype=np.float32)


def _as_grid(free) -> np.ndarray:
    grid = np.asarray(free)
    if grid.ndim != 2 or 0 in grid.shape:
        raise ValueError(f"free must be a non-empty 2-D grid, got shape {grid.shape}")
    if grid.dtype == np.bool_ and grid.flags.c_contiguous:
        return grid.view(np.uint8)
    if grid.dtype == np.uint8 and grid.flags.c_contiguous:
        return grid
    return np.ascontiguousarray(grid != 0, dtype=np.uint8)


def _as_clearance(clearance, grid: np.ndarray) -> tuple[np.ndarray, int]:
    if clearance is None:
        return _NO_CLEARANCE, 0
    clearance = np.ascontiguousarray(clearance, dtype=np.float32)
    if clearance.shape != grid.shape:
        raise ValueError(f"clearance must have the grid's shape {grid.shape}, got {clearance.shape}")
    return clearance, 1


def _as_points(points, ndim: int, name: str) -> np.ndarray:
    array = np.ascontiguousarray(points, dtype=np.float32)
    if array.ndim != ndim or array.shape[-1] != 2:
        raise ValueError(f"{name} must have shape {'(P, N, 2)' if ndim == 3 else '(S, 2)'}, got {array.shape}")
    return array


def pair_visibility(free, points, clearance=None) -> np.ndarray:
    """Visibility graph of each individual: points float32 (P, N, 2) px (x, y) -> float32 (P, N, N).

    Entry [p, i, j] is the length of segment i-j of individual p when it is free, ``inf`` when it is
    blocked, 0 on the diagonal; symmetric. ``free``: (H, W) bool or uint8, nonzero = traversable.
    ``clearance`` (optional, (H, W) float32): each cell centre's Euclidean distance to the nearest
    obstacle cell centre, the outside included (``mnhs_taichi.maps.grid.clearance``); it lets the walk
    skip open space and never changes an answer.
    """
    _require_runtime()
    grid = _as_grid(free)
    field, skip = _as_clearance(clearance, grid)
    points = _as_points(points, 3, "points")
    count, n = points.shape[:2]
    adj = np.zeros((count, n, n), dtype=np.float32)
    if count and n:
        _kernel_pair_visibility(grid, field, skip, points, adj)
    return adj


def segments_free(free, a, b, clearance=None) -> np.ndarray:
    """Line of sight for each segment a[s]-b[s]: a, b (S, 2) px (x, y) -> (S,) bool, True = free.

    ``free`` and ``clearance`` as for :func:`pair_visibility`.
    """
    _require_runtime()
    grid = _as_grid(free)
    field, skip = _as_clearance(clearance, grid)
    a = _as_points(a, 2, "a")
    b = _as_points(b, 2, "b")
    if a.shape != b.shape:
        raise ValueError(f"a and b must have the same shape, got {a.shape} and {b.shape}")
    out = np.zeros(len(a), dtype=np.uint8)
    if len(a):
        _kernel_segments_free(grid, field, skip, a, b, out)
    return out.astype(bool)


def farthest_chain(free, points, clearance=None, lookahead: int | None = None) -> np.ndarray:
    """The greedy string pull of ``points`` (N, 2) px in one launch: indices (K,) int32 of the points
    kept, from 0: after each kept point the farthest later one it sees (``segments_free``'s walk,
    the same answers), or the next one where it sees none. ``lookahead``: a kept point looks at most
    that many points beyond the next (None: to the last). ``free`` and ``clearance`` as for
    :func:`pair_visibility`."""
    _require_runtime()
    grid = _as_grid(free)
    field, skip = _as_clearance(clearance, grid)
    points = _as_points(points, 2, "points")
    if len(points) < 2:
        return np.zeros(len(points), dtype=np.int32)
    chain = np.zeros(len(points), dtype=np.int32)
    ahead = len(points) if lookahead is None else max(int(lookahead), 0)
    count = _kernel_farthest_chain(grid, field, skip, points, chain, min(ahead, len(points)))
    return chain[:count]
