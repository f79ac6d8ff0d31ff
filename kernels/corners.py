"""Exact line of sight between lattice points, and one visibility-graph expansion per launch
(the exact planner, ``mnhs_taichi/exact/corners.py``).

Coordinates are integers: a point (x, y) px of a map padded with one obstacle cell on every side is
``(2 (x + 1), 2 (y + 1))``, so obstacle corners (lattice points) and cell centres (start, goal) are
both exact. Cell (r, c) of the padded grid is the square ``[2c, 2c + 2] x [2r, 2r + 2]``.

The rule is the exact optimum's (``exact_optima.json``, SPEC "Engine"): a segment may touch an
obstacle square but never enter its open interior, never run between two obstacle cells that share
a side, and never pass through the point where two obstacle cells touch diagonally. The walk goes
strip by strip along the major axis as ``los.py`` does, but every comparison is an integer one
(64-bit: products stay below 2^40 on maps up to 2^18 px), so nothing is rounded.

This module never starts Taichi: call ``mnhs_taichi.init()`` (or ``ti.init``) first.
"""

import numpy as np
import taichi as ti

from kernels.shadows import BINS, box_hidden, fill, point_hidden
from kernels.tiles import box_gap, tile_span


@ti.func
def _blocked(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), x_major: ti.i32, v: ti.i64, u: ti.i64) -> ti.i32:
    """Is padded cell (row v, col u) an obstacle (major axis x), or (row u, col v) (major axis y)?"""
    row = ti.select(x_major, v, u)
    col = ti.select(x_major, u, v)
    return ti.cast(grid[row, col] == 0, ti.i32)


@ti.func
def _ceil_div(a: ti.i64, b: ti.i64) -> ti.i64:
    return -((-a) // b)   # b > 0; Taichi's // on integers floors, as Python's does


@ti.func
def _room(clearance: ti.types.ndarray(dtype=ti.f32, ndim=2), x_major: ti.i32, v: ti.i64, u: ti.i64) -> ti.f32:
    row = ti.select(x_major, v, u)
    col = ti.select(x_major, u, v)
    return clearance[row, col]


@ti.func
def func_sight(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), clearance: ti.types.ndarray(dtype=ti.f32, ndim=2),
                ax: ti.i64, ay: ti.i64, bx: ti.i64, by: ti.i64) -> ti.i32:
    """1 if the segment between doubled points a and b is free by the exact rule, else 0.

    Open space is skipped as in ``los.py``: a cell whose centre is ``C`` px from every obstacle cell
    centre frees the next ``floor((C - 1.5) / arc) - 1`` strips (``arc``: length per strip), which
    stay more than 0.08 px from every obstacle square, so no touching, pinch or edge case is skipped."""
    x_major = ti.cast(ti.abs(bx - ax) >= ti.abs(by - ay), ti.i32)
    ua = ti.select(x_major, ax, ay)
    va = ti.select(x_major, ay, ax)
    ub = ti.select(x_major, bx, by)
    vb = ti.select(x_major, by, bx)
    if ub < ua:
        ua, ub = ub, ua
        va, vb = vb, va
    du = ub - ua
    dv = vb - va
    ok = 1
    strip = ua // 2
    last = _ceil_div(ub, 2) - 1
    arc = ti.sqrt(1.0 + ti.cast(dv * dv, ti.f32) / ti.cast(ti.max(du * du, 1), ti.f32))
    while strip <= last and ok == 1:
        lattice = 2 * strip > ua   # the strip starts at a lattice column inside the segment
        room = ti.cast(0.0, ti.f32)
        if dv == 0:
            if va % 2 == 0:   # along a grid line: not between two obstacles, not through a pinch
                j = va // 2
                if _blocked(grid, x_major, j - 1, strip) == 1 and _blocked(grid, x_major, j, strip) == 1:
                    ok = 0
                falling = _blocked(grid, x_major, j - 1, strip - 1) + _blocked(grid, x_major, j, strip)
                rising = _blocked(grid, x_major, j - 1, strip) + _blocked(grid, x_major, j, strip - 1)
                if lattice and (falling == 2 or rising == 2):   # a diagonal pair blocked: a pinch point
                    ok = 0
                room = ti.max(_room(clearance, x_major, j - 1, strip), _room(clearance, x_major, j, strip))
            elif _blocked(grid, x_major, va // 2, strip) == 1:
                ok = 0
            else:
                room = _room(clearance, x_major, va // 2, strip)
        else:
            u0 = ti.max(2 * strip, ua)
            u1 = ti.min(2 * strip + 2, ub)
            n0 = va * du + (u0 - ua) * dv   # the minor coordinate at u0, times du
            n1 = va * du + (u1 - ua) * dv
            lo = ti.min(n0, n1)
            hi = ti.max(n0, n1)
            # Rows whose open square meets the open stretch (lo, hi) / du of this strip.
            room = ti.cast(1.0e9, ti.f32)
            for row in range(ti.cast(lo // (2 * du), ti.i32), ti.cast(_ceil_div(hi, 2 * du), ti.i32)):
                if _blocked(grid, x_major, ti.cast(row, ti.i64), strip) == 1:
                    ok = 0
                room = ti.min(room, _room(clearance, x_major, ti.cast(row, ti.i64), strip))
            if lattice and n0 % (2 * du) == 0:   # through lattice point (strip, j): the two cells beside
                j = n0 // (2 * du)
                if dv > 0:
                    if _blocked(grid, x_major, j - 1, strip) == 1 and _blocked(grid, x_major, j, strip - 1) == 1:
                        ok = 0
                elif _blocked(grid, x_major, j - 1, strip - 1) == 1 and _blocked(grid, x_major, j, strip) == 1:
                    ok = 0
        strip += 1 + ti.max(0, ti.cast(ti.floor((room - 1.5) / arc), ti.i64) - 1)
    return ok


@ti.func
def probes_free(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), ax: ti.i64, ay: ti.i64, bx: ti.i64,
                 by: ti.i64) -> ti.i32:
    """0 if one of the points a + k/8 (b - a), k = 1..7, lies strictly inside an obstacle cell (then
    the segment is blocked), else 1 (undecided). In units of 1/8 doubled px the points are integers,
    and a padded cell is 16 of them wide, so the test is exact."""
    ok = 1
    for k in range(1, 8):
        x8 = 8 * ax + k * (bx - ax)
        y8 = 8 * ay + k * (by - ay)
        if x8 % 16 != 0 and y8 % 16 != 0 and grid[y8 // 16, x8 // 16] == 0:
            ok = 0
    return ok


@ti.kernel
def _kernel_sight(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), clearance: ti.types.ndarray(dtype=ti.f32, ndim=2),
                  a: ti.types.ndarray(dtype=ti.i64, ndim=2), b: ti.types.ndarray(dtype=ti.i64, ndim=2),
                  out: ti.types.ndarray(dtype=ti.u8, ndim=1)):
    for k in range(a.shape[0]):
        out[k] = ti.cast(func_sight(grid, clearance, a[k, 0], a[k, 1], b[k, 0], b[k, 1]), ti.u8)


@ti.kernel
def _kernel_expand(grid: ti.types.ndarray(dtype=ti.u8, ndim=2), clearance: ti.types.ndarray(dtype=ti.f32, ndim=2),
                   nodes: ti.types.ndarray(dtype=ti.i64, ndim=2), tiles: ti.types.ndarray(dtype=ti.i64, ndim=2),
                   state: ti.types.ndarray(dtype=ti.f64, ndim=2), tile_h: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   batch: ti.types.ndarray(dtype=ti.i64, ndim=2),
                   hits: ti.types.ndarray(dtype=ti.i64, ndim=2), steps: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   shadow: ti.types.ndarray(dtype=ti.f64, ndim=2), gx: ti.i64, gy: ti.i64, bound: ti.f64):
    # nodes[c] = (x, y, sx, sy): doubled position and the direction to its obstacle cell ((0, 0) for
    # the start and goal), grouped by tile; tiles[t] = (x0, y0, x1, y1, first, split, mixed, end):
    # the bounding box of the tile's nodes and their index ranges (see below); state[c] = (h, g),
    # tile_h[t] the least h of the tile's nodes;
    # batch[k] = (node, ax, ay): the nodes to expand and their arrival directions, shadow[k] what the
    # squares near node k hide (``shadows.py``). Hit m is (k, c) = hits[m + 1] at distance steps[m];
    # hits[0, 0] counts them, kept or not.
    n_tiles = tiles.shape[0]
    hits[0, 0] = 0
    for k in range(batch.shape[0]):
        fill(grid, shadow, k, nodes[batch[k, 0], 0], nodes[batch[k, 0], 1])
    for kt in range(batch.shape[0] * n_tiles):
        k = kt // n_tiles
        t = kt % n_tiles
        node = batch[k, 0]
        ax = batch[k, 1]
        ay = batch[k, 2]
        vx = nodes[node, 0]
        vy = nodes[node, 1]
        side = ax * nodes[node, 3] - ay * nodes[node, 2]   # which side of the arrival its obstacle is on
        g_node = state[node, 1]
        x0 = ti.cast(tiles[t, 0], ti.f64)
        y0 = ti.cast(tiles[t, 1], ti.f64)
        x1 = ti.cast(tiles[t, 2], ti.f64)
        y1 = ti.cast(tiles[t, 3], ti.f64)
        # Can any node of the tile lie on a path under the bound? (A lower bound, rounded down.)
        gap = box_gap(ti.cast(vx, ti.f64), ti.cast(vy, ti.f64), x0, y0, x1, y1)
        reach = 0.5 * gap + ti.max(
            0.5 * box_gap(ti.cast(gx, ti.f64), ti.cast(gy, ti.f64), x0, y0, x1, y1), tile_h[t])
        # Is any of the tile on the side the path turns to? (The cross product is linear: its
        # largest value over the box is at a box corner.)
        turn = ti.cast(1, ti.i64)
        if ax != 0 or ay != 0:
            turn = ti.max(ti.max((ax * (tiles[t, 1] - vy) - ay * (tiles[t, 0] - vx)) * side,
                                 (ax * (tiles[t, 3] - vy) - ay * (tiles[t, 0] - vx)) * side),
                          ti.max((ax * (tiles[t, 1] - vy) - ay * (tiles[t, 2] - vx)) * side,
                                 (ax * (tiles[t, 3] - vy) - ay * (tiles[t, 2] - vx)) * side))
        lo, hi, _ = tile_span(tiles, t, vx, vy)
        if g_node + reach * (1.0 - 1e-12) < bound and turn > 0 and lo < hi:  # noqa: SIM102
            if box_hidden(shadow, k, vx, vy, tiles[t, 0], tiles[t, 1], tiles[t, 2], tiles[t, 3], gap) == 0:
                for c in range(ti.cast(lo, ti.i32), ti.cast(hi, ti.i32)):
                    dx = nodes[c, 0] - vx
                    dy = nodes[c, 1] - vy
                    # Tangent at c: both obstacle edges at c on one side of the line (the goal has none).
                    ok = (dx != 0 or dy != 0) and dx * dy * nodes[c, 2] * nodes[c, 3] <= 0
                    # Taut at node: the path turns around node's obstacle cell (the start has no arrival).
                    if ok and (ax != 0 or ay != 0):
                        ok = (ax * dy - ay * dx) * side > 0
                    if ok:
                        length = 0.5 * ti.sqrt(ti.cast(dx * dx + dy * dy, ti.f64))
                        # (Taichi evaluates both sides of `and`: the walk needs an `if` of its own.)
                        if g_node + length < state[c, 1] and g_node + length + state[c, 0] < bound:  # noqa: SIM102
                            if point_hidden(shadow, k, dx, dy) == 0 and probes_free(grid, vx, vy, nodes[c, 0], nodes[c, 1]) == 1:  # noqa: SIM102
                                if func_sight(grid, clearance, vx, vy, nodes[c, 0], nodes[c, 1]) == 1:
                                    m = ti.atomic_add(hits[0, 0], 1)
                                    if m < steps.shape[0]:   # beyond: counted, not kept (the caller retries)
                                        hits[m + 1, 0] = k
                                        hits[m + 1, 1] = c
                                        steps[m] = length


def _require_runtime() -> None:
    if ti.lang.impl.get_runtime().prog is None:
        raise RuntimeError("Taichi is not started: call mnhs_taichi.init(arch=...) before the kernels")


def sight(grid: np.ndarray, clearance: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """grid uint8 (padded, 1 = free) and its clearance (``CornerGraph.clearance``), a, b int64 (S, 2)
    doubled points -> (S,) bool, True = free."""
    _require_runtime()
    a = np.ascontiguousarray(a, dtype=np.int64).reshape(-1, 2)
    b = np.ascontiguousarray(b, dtype=np.int64).reshape(-1, 2)
    out = np.zeros(len(a), dtype=np.uint8)
    if len(a):
        _kernel_sight(grid, clearance, a, b, out)
    return out.astype(bool)


def expand(grid, clearance, nodes, tiles, state, tile_h, batch, hits, steps, goal, bound: float):
    """Expand the nodes of ``batch`` (K, 3) = (node, arrival x, arrival y) at once: for each, the nodes
    ``c`` it sees that are tangent at c, taut at the node for its arrival and improve ``g``
    (``state[:, 1]``) under ``bound``, with the heuristic ``state[:, 0]`` toward the doubled point
    ``goal`` (``tile_h``: its least value in each tile). ``nodes`` grouped by ``tiles.tiles``; ``hits`` (K N + 1, 2) int64 and ``steps`` (K N)
    scratch (at least N + 1 and N long). Returns ``(k, c, length)`` arrays sorted by k, then c, or
    None when there were more hits than ``steps`` holds."""
    batch = np.ascontiguousarray(batch, dtype=np.int64)
    shadow = np.empty((len(batch), BINS))
    _kernel_expand(grid, clearance, nodes, tiles, state, tile_h, batch, hits, steps, shadow, int(goal[0]), int(goal[1]),
                   float(bound))
    count = int(hits[0, 0])
    if count > len(steps):
        return None
    found, lengths = hits[1:count + 1], steps[:count]
    order = np.lexsort((found[:, 1], found[:, 0]))
    return found[order, 0], found[order, 1], lengths[order]


@ti.kernel
def _kernel_steps(cells: ti.types.ndarray(dtype=ti.u8, ndim=1),
                  queue: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  steps: ti.types.ndarray(dtype=ti.i32, ndim=1), source: ti.i32, width: ti.i32,
                  limit: ti.i32):
    # Breadth first from the source cell over the free cells (flat, rows ``width`` long), 8 moves of
    # one step each, diagonal ones even between two obstacle cells (a lower bound needs no more than
    # that); -1: not reached, or farther than ``limit``.
    ti.loop_config(serialize=True)
    for _ in range(1):
        steps[source] = 0
        queue[0] = source
        head = 0
        tail = 1
        while head < tail:
            node = queue[head]
            head += 1
            if steps[node] < limit:   # (a node at the limit is counted, not expanded)
                for k in ti.static((0, 1, 2, 3, 5, 6, 7, 8)):   # k = 3 (dr + 1) + dc + 1: move (dr, dc)
                    nb = node + (k // 3 - 1) * width + k % 3 - 1
                    if cells[nb] == 1 and steps[nb] < 0:   # the padding is obstacle: never off the grid
                        steps[nb] = steps[node] + 1
                        queue[tail] = nb
                        tail += 1


def steps_from(grid: np.ndarray, cell, limit: int = 2**31 - 1) -> np.ndarray:
    """(H, W) int32: the fewest 8-moves from padded cell ``cell`` (row, col) to each free cell of the
    padded ``grid`` (1 = free), -1 where it cannot go or the count would pass ``limit``
    (``mnhs_taichi/exact/bounds.py``'s bound)."""
    _require_runtime()
    steps = np.full(grid.size, -1, dtype=np.int32)
    cells = np.ascontiguousarray(grid, dtype=np.uint8).reshape(-1)
    source = int(cell[0]) * grid.shape[1] + int(cell[1])
    _kernel_steps(cells, np.zeros(grid.size, dtype=np.int32), steps, source, int(grid.shape[1]),
                  int(min(limit, 2**31 - 1)))
    return steps.reshape(grid.shape)
