"""The float64 reference of the line-of-sight rule (SPEC, "Geometry").

Points are ``(x, y)`` in px, ``x`` = column, ``y`` = row, origin at the image's top-left corner;
cell ``(r, c)`` is the closed square ``[c, c+1] x [r, r+1]``. A segment is blocked when the closed
segment meets any closed obstacle square, or any cell outside the map: touching counts, so a
segment through the corner shared by two diagonal obstacle cells is blocked.

The test is a walk along the segment's major axis. In each unit strip ``[s, s+1]`` of that axis the
segment spans a minor-axis interval ``[lo, hi]`` of length <= 1, and the closed cells it meets in
the strip are exactly rows ``ceil(lo) - 1 .. floor(hi)`` (at most three). Nothing is sampled: the
only error is float64 rounding (~1e-12 px), far inside SPEC's eps = 1e-3 px band. The Taichi kernel
in ``kernels/los.py`` runs the same walk in float32.
"""

import math

import numpy as np


def _strip_cells(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All cells (rows, cols) whose closed square meets the closed segment a-b, float64."""
    (ax, ay), (bx, by) = a, b
    x_major = abs(bx - ax) >= abs(by - ay)
    ua, va, ub, vb = (ax, ay, bx, by) if x_major else (ay, ax, by, bx)
    slope = (vb - va) / (ub - ua) if ub != ua else 0.0
    u_lo, u_hi = min(ua, ub), max(ua, ub)
    strips = np.arange(np.ceil(u_lo) - 1, np.floor(u_hi) + 1)
    u0 = np.maximum(strips, u_lo)
    u1 = np.minimum(strips + 1, u_hi)
    v0 = va + (u0 - ua) * slope
    v1 = va + (u1 - ua) * slope
    first = np.ceil(np.minimum(v0, v1)) - 1
    last = np.floor(np.maximum(v0, v1))
    offsets = np.arange(3)
    minor = first[:, None] + offsets[None, :]
    keep = minor <= last[:, None]
    major = np.broadcast_to(strips[:, None], minor.shape)
    major, minor = major[keep].astype(np.int64), minor[keep].astype(np.int64)
    return (minor, major) if x_major else (major, minor)


def segment_blocked(free: np.ndarray, a, b) -> bool:
    """True if the segment a-b (px, (x, y)) meets an obstacle cell or leaves the map."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return True
    rows, cols = _strip_cells(a, b)
    height, width = free.shape
    inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    if not inside.all():
        return True
    return not bool(free[rows, cols].all())


def segments_blocked(free: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`segment_blocked` for each row of a, b (S, 2) -> (S,) bool: the same walk, every strip of
    every segment in one pass of array arithmetic (the same float64 operations in the same order, so
    the same answers)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    blocked = ~(np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1))
    live = np.flatnonzero(~blocked)
    if len(live) == 0:
        return blocked
    a, b = a[live], b[live]
    x_major = np.abs(b[:, 0] - a[:, 0]) >= np.abs(b[:, 1] - a[:, 1])
    major, minor = np.where(x_major, 0, 1), np.where(x_major, 1, 0)
    rows = np.arange(len(a))
    ua, va, ub, vb = a[rows, major], a[rows, minor], b[rows, major], b[rows, minor]
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(ub != ua, (vb - va) / np.where(ub != ua, ub - ua, 1.0), 0.0)
    u_lo, u_hi = np.minimum(ua, ub), np.maximum(ua, ub)
    first_strip = np.ceil(u_lo) - 1
    counts = (np.floor(u_hi) + 1 - first_strip).astype(np.int64)
    seg = np.repeat(rows, counts)
    strips = first_strip[seg] + (np.arange(len(seg)) - np.repeat(np.cumsum(counts) - counts, counts))
    u0 = np.maximum(strips, u_lo[seg])
    u1 = np.minimum(strips + 1, u_hi[seg])
    v0 = va[seg] + (u0 - ua[seg]) * slope[seg]
    v1 = va[seg] + (u1 - ua[seg]) * slope[seg]
    first = np.ceil(np.minimum(v0, v1)) - 1
    last = np.floor(np.maximum(v0, v1))
    cells_minor = first[:, None] + np.arange(3)[None, :]
    keep = cells_minor <= last[:, None]
    owner = np.broadcast_to(seg[:, None], keep.shape)[keep]
    cells_major = np.broadcast_to(strips[:, None], keep.shape)[keep].astype(np.int64)
    cells_minor = cells_minor[keep].astype(np.int64)
    along_x = x_major[owner]
    r, c = np.where(along_x, cells_minor, cells_major), np.where(along_x, cells_major, cells_minor)
    height, width = free.shape
    inside = (r >= 0) & (r < height) & (c >= 0) & (c < width)
    bad = ~inside
    bad[inside] = ~free[r[inside], c[inside]]
    blocked[live] = np.bincount(owner[bad], minlength=len(live)) > 0
    return blocked


def path_length(path: np.ndarray) -> float:
    """Sum of the Euclidean segment lengths of a (K, 2) polyline, px."""
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def validate_path(free: np.ndarray, path: np.ndarray) -> bool:
    """True if every segment of the (K, 2) polyline is free by the float64 rule (K >= 1)."""
    path = np.asarray(path, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) == 0:
        return False
    if len(path) == 1:
        return not segment_blocked(free, path[0], path[0])
    return not segments_blocked(free, path[:-1], path[1:]).any()


def _segment_box_distance(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(B,) exact distance px from segment a[i]-b[i] to the closed box boxes[i] (x0, y0, x1, y1); a, b
    (2,) for one segment or (B, 2), one per box: 0 where they meet, else the least of the endpoints'
    distances to the box and the box corners' to the segment (two disjoint convex polygons are
    nearest at a vertex of one of them)."""
    a, b = np.broadcast_to(a, (len(boxes), 2)), np.broadcast_to(b, (len(boxes), 2))
    d = b - a
    t_lo, t_hi = np.zeros(len(boxes)), np.ones(len(boxes))
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis in (0, 1):
            lo, hi, start, step = boxes[:, axis], boxes[:, axis + 2], a[:, axis], d[:, axis]
            still = step == 0.0
            t1, t2 = (lo - start) / step, (hi - start) / step
            t_lo = np.where(still, t_lo, np.maximum(t_lo, np.minimum(t1, t2)))
            t_hi = np.where(still, np.where((start < lo) | (start > hi), -1.0, t_hi),
                            np.minimum(t_hi, np.maximum(t1, t2)))
    meets = t_lo <= t_hi

    def point_box(p):
        dx = np.maximum(np.maximum(boxes[:, 0] - p[:, 0], p[:, 0] - boxes[:, 2]), 0.0)
        dy = np.maximum(np.maximum(boxes[:, 1] - p[:, 1], p[:, 1] - boxes[:, 3]), 0.0)
        return np.hypot(dx, dy)

    best = np.minimum(point_box(a), point_box(b))
    length2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    positive = length2 > 0
    for cx, cy in ((0, 1), (2, 1), (0, 3), (2, 3)):
        corner_x, corner_y = boxes[:, cx], boxes[:, cy]
        along = (corner_x - a[:, 0]) * d[:, 0] + (corner_y - a[:, 1]) * d[:, 1]
        t = np.where(positive, np.clip(along / np.where(positive, length2, 1.0), 0.0, 1.0), 0.0)
        best = np.minimum(best, np.hypot(a[:, 0] + t * d[:, 0] - corner_x, a[:, 1] + t * d[:, 1] - corner_y))
    return np.where(meets, 0.0, best)


_PIECE = 16.0   # px: path_clearance measures a long segment in pieces this long


def path_clearance(free: np.ndarray, path: np.ndarray, reach: float = math.inf) -> float:
    """The least distance px from the polyline ``path`` (K, 2) to any obstacle square of ``free`` or
    the outside of the map, exact in float64. Obstacles farther than ``reach`` from a segment's
    bounding box are not looked at (the answer is then ``min(true clearance, beyond reach)``)."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    height, width = free.shape
    # The outside: distance to the border is linear along a segment, least at a vertex.
    best = float(np.min([path[:, 0], width - path[:, 0], path[:, 1], height - path[:, 1]]))
    margin = min(reach, max(height, width))
    a, b = _pieces(path, reach)
    # Each piece's window: its bounding box grown by the margin, in whole cells, inside the map.
    low = np.maximum(np.floor(np.minimum(a, b) - margin).astype(np.int64), 0)
    high = np.clip(np.ceil(np.maximum(a, b) + margin).astype(np.int64), 0, [width, height])
    if math.isfinite(reach):
        owner, cols, rows = _windows_gathered(free, low, high)
        found = [(owner, cols, rows)] if len(owner) else []
    else:   # windows as large as the map: one at a time
        found = []
        for k, ((x0, y0), (x1, y1)) in enumerate(zip(low, high)):
            rows, cols = np.nonzero(~free[y0:y1, x0:x1])
            if len(rows):
                found.append((k, cols + x0, rows + y0))
    for owner, cols, rows in found:
        boxes = np.stack([cols, rows, cols + 1, rows + 1], axis=1).astype(np.float64)
        best = min(best, float(_segment_box_distance(a[owner], b[owner], boxes).min()))
    return best


def _pieces(path: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The segments of ``path`` (K >= 1 points; one point is one segment) cut, with a finite
    ``reach``, into ``count = max(1, ceil(length / _PIECE))`` equal pieces each, so only the obstacles
    near a long segment are measured (its distance is the least over its pieces): the ends (P, 2) of
    every piece. A segment's cuts lie at i * (1 / count) of it, its end exactly at 1 (np.linspace's
    arithmetic)."""
    a, b = (path[:-1], path[1:]) if len(path) > 1 else (path[:1], path[:1])
    count = np.ones(len(a), dtype=np.int64)
    if math.isfinite(reach):
        count = np.maximum(np.ceil(np.hypot(*(b - a).T) / _PIECE).astype(np.int64), 1)
    owner = np.repeat(np.arange(len(a)), count)
    index = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)   # i, 0 .. count - 1
    ratio = 1.0 / count[owner]
    t0 = index * ratio
    t1 = np.where(index + 1 == count[owner], 1.0, (index + 1) * ratio)
    d = b[owner] - a[owner]
    return a[owner] + t0[:, None] * d, a[owner] + t1[:, None] * d


def _windows_gathered(free: np.ndarray, low: np.ndarray, high: np.ndarray) -> tuple:
    """The obstacle cells in each window [low, high) (x, y) of ``free``: (window, column, row) arrays,
    every window in one gather of a (windows, rows, columns) block as tall and wide as the largest."""
    height, width = free.shape
    size = np.maximum(high - low, 0).max(axis=0)
    xs = low[:, 0, None] + np.arange(size[0])[None, :]
    ys = low[:, 1, None] + np.arange(size[1])[None, :]
    inside = (ys < high[:, 1, None])[:, :, None] & (xs < high[:, 0, None])[:, None, :]
    flat = (np.minimum(ys, height - 1) * width)[:, :, None] + np.minimum(xs, width - 1)[:, None, :]
    hits = np.flatnonzero(~np.ravel(free)[flat] & inside)
    cells = np.ravel(flat)[hits]
    return hits // (size[0] * size[1]), cells % width, cells // width


def keeps_clearance(free: np.ndarray, path: np.ndarray, radius: float) -> bool:
    """True if every point of ``path`` is at least ``radius`` px from every obstacle square and the
    outside (float64; 1e-9 px of rounding allowed)."""
    return radius <= 0 or path_clearance(free, path, reach=radius + 1.0) >= radius - 1e-9
