"""The shadows of the obstacle cells near a node, for the exact planner's expansion
(``kernels/corners.py``): whole tiles of corners that no segment from the node can reach are skipped
before any line of sight is walked.

Seen from a node v, an obstacle square S that does not contain v covers an open range of directions
(between the tangents from v to its corners). A segment from v whose direction lies strictly inside
that range enters the open interior of S, so when it is longer than the distance from v to S's
farthest corner it crosses S and is blocked, whatever the touching rule. The directions round v are
cut into ``BINS`` bins, equal in a pseudo-angle (no trigonometry); ``shadow[k, b]`` is the least such distance over the squares near node
k whose range holds the whole of bin b (a margin of ``EPS`` rad on either side against rounding), or
``FAR`` where none does. A point in bin b farther than ``shadow[k, b]`` is hidden from the node: the
test only ever skips what the exact walk would reject, so the search is unchanged.

Coordinates are the doubled, padded ones of ``corners.py``: cell (r, c) is the square
``[2c, 2c + 2] x [2r, 2r + 2]``.
"""

import numpy as np
import taichi as ti

BINS = 1024         # over a turn, in the pseudo-angle below
REACH = 12          # cells: the squares within this many cells of the node cast the shadows
EPS = 1e-9          # pseudo-angle units (4 a turn)
FAR = 1e30
WIDTH = 4.0 / BINS


@ti.func
def _pseudo(x: ti.f64, y: ti.f64) -> ti.f64:
    """A direction's "diamond angle" in [0, 4): 0 along +x, 1 along +y, 2 along -x, 3 along -y,
    increasing with the true angle, and 2 more for the opposite direction (a half turn is 2)."""
    p = 0.0
    if y >= 0.0:
        p = y / (x + y) if x >= 0.0 else 1.0 - x / (y - x)
    else:
        p = 2.0 - y / (-x - y) if x < 0.0 else 3.0 + x / (x - y)
    return p


@ti.func
def _spread(x0: ti.f64, y0: ti.f64, x1: ti.f64, y1: ti.f64):
    """The directions of the box [x0, x1] x [y0, y1] seen from the origin, which is not inside it
    (at most one of its corners): (least, largest) pseudo-angle over its corners other than the
    origin, the largest less than 2 (half a turn) above the least, and up to 8."""
    lo = ti.cast(FAR, ti.f64)
    hi = -ti.cast(FAR, ti.f64)
    low_lo = ti.cast(FAR, ti.f64)      # the same with the corners below 2 moved a turn on
    low_hi = -ti.cast(FAR, ti.f64)
    for q in ti.static(range(4)):
        qx = x0 if q % 2 == 0 else x1
        qy = y0 if q // 2 == 0 else y1
        if qx != 0.0 or qy != 0.0:
            p = _pseudo(qx, qy)
            lo = ti.min(lo, p)
            hi = ti.max(hi, p)
            turned = p + 4.0 if p < 2.0 else p
            low_lo = ti.min(low_lo, turned)
            low_hi = ti.max(low_hi, turned)
    if hi - lo > 2.0:   # the box straddles the +x axis
        lo, hi = low_lo, low_hi
    return lo, hi


@ti.func
def fill(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), shadow: ti.types.ndarray(dtype=ti.f64, ndim=2), k: ti.i32,
         vx: ti.i64, vy: ti.i64):
    """``shadow[k]`` for the doubled point (vx, vy)."""
    for b in range(BINS):
        shadow[k, b] = FAR
    for dr, dc in ti.ndrange((-REACH, REACH + 1), (-REACH, REACH + 1)):
        row = vy // 2 + dr
        col = vx // 2 + dc
        if 0 <= row < grid.shape[0] and 0 <= col < grid.shape[1] and grid[row, col] == 0:
            x0 = ti.cast(2 * col - vx, ti.f64)
            y0 = ti.cast(2 * row - vy, ti.f64)
            lo, hi = _spread(x0, y0, x0 + 2.0, y0 + 2.0)
            far = ti.sqrt(ti.max(x0 * x0, (x0 + 2.0) * (x0 + 2.0)) + ti.max(y0 * y0, (y0 + 2.0) * (y0 + 2.0)))
            first = ti.cast(ti.ceil((lo + EPS) / WIDTH), ti.i32)
            last = ti.cast(ti.floor((hi - EPS) / WIDTH), ti.i32)   # the bins first .. last - 1
            for b in range(first, last):
                slot = (b % BINS + BINS) % BINS
                shadow[k, slot] = ti.min(shadow[k, slot], far)


@ti.kernel
def _kernel_shadows(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), nodes: ti.types.ndarray(dtype=ti.i64, ndim=2),
                    batch: ti.types.ndarray(dtype=ti.i64, ndim=2), shadow: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    for k in range(batch.shape[0]):
        fill(grid, shadow, k, nodes[batch[k, 0], 0], nodes[batch[k, 0], 1])


@ti.func
def box_hidden(shadow: ti.types.ndarray(dtype=ti.f64, ndim=2), k: ti.i32, vx: ti.i64, vy: ti.i64, x0: ti.i64,
               y0: ti.i64, x1: ti.i64, y1: ti.i64, gap: ti.f64) -> ti.i32:
    """1 when every point of the box [x0, x1] x [y0, y1] (doubled) is hidden from node k at (vx, vy),
    ``gap`` (doubled) the box's distance from it; 0 when it may not be (the node in or at the box)."""
    hidden = 0
    if gap > 0.0:
        lo, hi = _spread(ti.cast(x0 - vx, ti.f64), ti.cast(y0 - vy, ti.f64), ti.cast(x1 - vx, ti.f64),
                         ti.cast(y1 - vy, ti.f64))
        first = ti.cast(ti.floor((lo - EPS) / WIDTH), ti.i32)
        last = ti.cast(ti.floor((hi + EPS) / WIDTH), ti.i32)
        if last - first < BINS // 4:
            hidden = 1
            b = first
            while b <= last and hidden == 1:
                if shadow[k, (b % BINS + BINS) % BINS] >= gap:
                    hidden = 0
                b += 1
    return hidden


@ti.func
def point_hidden(shadow: ti.types.ndarray(dtype=ti.f64, ndim=2), k: ti.i32, dx: ti.i64, dy: ti.i64) -> ti.i32:
    """1 when the point (dx, dy) from node k (doubled, not the node itself) is hidden from it, else 0."""
    x = ti.cast(dx, ti.f64)
    y = ti.cast(dy, ti.f64)
    b = ti.cast(ti.floor(_pseudo(x, y) / WIDTH), ti.i32)
    return ti.cast(shadow[k, (b % BINS + BINS) % BINS] < ti.sqrt(x * x + y * y), ti.i32)


@ti.kernel
def _kernel_hidden(shadow: ti.types.ndarray(dtype=ti.f64, ndim=2), offsets: ti.types.ndarray(dtype=ti.i64, ndim=2),
                   out: ti.types.ndarray(dtype=ti.u8, ndim=1)):
    for m in range(offsets.shape[0]):
        out[m] = ti.cast(point_hidden(shadow, 0, offsets[m, 0], offsets[m, 1]), ti.u8)


def hidden(grid: np.ndarray, node: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(P,) bool: which doubled ``points`` (P, 2) the squares near the doubled ``node`` hide from it,
    by the shadows ``corners.expand`` uses (for the tests)."""
    shadow = np.empty((1, BINS))
    nodes = np.ascontiguousarray(np.r_[node, 0, 0][None, :], dtype=np.int64)
    _kernel_shadows(grid, nodes, np.zeros((1, 3), dtype=np.int64), shadow)
    out = np.zeros(len(points), dtype=np.uint8)
    _kernel_hidden(shadow, np.ascontiguousarray(points - node, dtype=np.int64), out)
    return out.astype(bool)
