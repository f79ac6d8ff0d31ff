"""The obstacle zones drawn into the re-plan's grids (``sim/occupancy.py``) in one launch: every
zone's cells cleared in copies of the static grids, and the blocks they touch marked.

A zone's cells in row y are the run of columns ``occupancy.runs`` finds, by the same float64
arithmetic: the square of cell (x, y) comes within ``reach`` of a core box of half size (hx, hy) at
(cx, cy) when |x + 0.5 - cx| < hx + 0.5 + sqrt(reach^2 - e^2), e the row's distance to the box grown
by half a cell. Cells whose centres lie within ``keep`` px of the robot are left free (``spared``).

The zones come in groups (the copies of one obstacle along its sweep, ``world.zones``), which
overlap one another several times over. A group's runs in a row are merged as they come: a run that
meets or touches the one being gathered joins it, any other sends it to be drawn, so each cell is
written about once instead of once per copy that covers it. Every run is drawn, within one drawn
run or another, whatever the grouping: the grouping saves work, the cells do not depend on it.
The groups run in parallel; two that share a cell both write 0 there, so the order does not matter.
32-bit integers only. This module never starts Taichi.
"""

import taichi as ti


@ti.func
def _columns(zone: ti.template(), k: ti.i32, reach: ti.f64, y: ti.i32, width: ti.i32):
    """Zone k's run of columns [first, end) in row y (first >= end: none)."""
    cx, cy, hx, hy = zone[k, 0], zone[k, 1], zone[k, 2], zone[k, 3]
    first, end = 0, 0
    e = ti.max(ti.abs(ti.cast(y, ti.f64) + 0.5 - cy) - hy - 0.5, 0.0)
    room = reach * reach - e * e
    if room > 0:
        half_width = hx + 0.5 + ti.sqrt(room)
        first = ti.cast(ti.min(ti.max(ti.floor(cx - half_width - 0.5) + 1.0, 0.0), width), ti.i32)
        end = ti.cast(ti.min(ti.max(ti.ceil(cx + half_width - 0.5), 0.0), width), ti.i32)
    return first, end


@ti.func
def _run(y: ti.i32, first: ti.i32, end: ti.i32, which: ti.i32, px: ti.f64, py: ti.f64, keep: ti.f64,
         block: ti.i32, width: ti.i32, free: ti.template(), grown: ti.template(), near: ti.template()):
    """Columns [first, end) of row y cleared in free (which 0) or grown (1, its blocks marked in near),
    except the cells whose centres lie within keep px of (px, py)."""
    stride = (width + block - 1) // block   # the grids are flat, row after row
    if which == 1:
        for b in range(first // block, (end - 1) // block + 1):
            near[(y // block) * stride + b] = 1
    dy = ti.cast(y, ti.f64) + 0.5 - py
    row = y * width
    # dx^2 + dy^2 >= dy^2 in floating point too: a row farther than keep spares nothing.
    if dy * dy > keep * keep:
        if which == 0:
            for x in range(first, end):
                free[row + x] = 0
        else:
            for x in range(first, end):
                grown[row + x] = 0
    else:
        for x in range(first, end):
            dx = ti.cast(x, ti.f64) + 0.5 - px
            if dx * dx + dy * dy > keep * keep:
                if which == 0:
                    free[row + x] = 0
                else:
                    grown[row + x] = 0


@ti.kernel
def _kernel_draw(zone: ti.types.ndarray(dtype=ti.f64, ndim=2), starts: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 px: ti.f64, py: ti.f64, keep_free: ti.f64, keep_grown: ti.f64, block: ti.i32, height: ti.i32,
                 width: ti.i32, free: ti.types.ndarray(dtype=ti.u8, ndim=1),
                 grown: ti.types.ndarray(dtype=ti.u8, ndim=1), near: ti.types.ndarray(dtype=ti.u8, ndim=1)):
    # zone[k]: cx, cy, hx, hy, the reach of a cell of free, that of grown; group g: zones starts[g] ..
    for g, which in ti.ndrange(starts.shape[0] - 1, 2):
        keep = keep_free if which == 0 else keep_grown
        top, bottom = height, 0
        for k in range(starts[g], starts[g + 1]):
            cy, hy, reach = zone[k, 1], zone[k, 3], zone[k, 4 + which]
            # Every bound is clamped to the grid as a float first: a zone far off the map casts safely.
            first_row = ti.min(ti.max(ti.floor(cy - hy - reach - 1.0), 0.0), height)
            past_last = ti.min(ti.max(ti.floor(cy + hy + reach) + 2.0, 0.0), height)
            top = ti.min(top, ti.cast(first_row, ti.i32))
            bottom = ti.max(bottom, ti.cast(past_last, ti.i32))
        for y in range(top, bottom):
            first, end = 0, 0   # the run being gathered (empty: none yet)
            for k in range(starts[g], starts[g + 1]):
                a, b = _columns(zone, k, zone[k, 4 + which], y, width)
                if a < b:
                    if first < end and a <= end and b >= first:
                        first, end = ti.min(first, a), ti.max(end, b)
                    else:
                        if first < end:
                            _run(y, first, end, which, px, py, keep, block, width, free, grown, near)
                        first, end = a, b
            if first < end:
                _run(y, first, end, which, px, py, keep, block, width, free, grown, near)


def draw(zone, starts, position, keep_free: float, keep_grown: float, block: int, free, grown, near) -> None:
    """Each row of ``zone`` ((N, 6) float64: cx, cy, hx, hy, its reach in free, in grown) drawn into
    ``free`` and ``grown`` ((H, W) uint8) as 0, except within ``keep_free`` / ``keep_grown`` px of
    ``position``; ``near`` (coarse, uint8) set to 1 on each ``block`` x ``block`` block that holds a
    cell of a zone's reach in grown (spared or not). ``starts`` (int32, G + 1 increasing, from 0 to N):
    group g is the rows starts[g] to starts[g + 1] - 1."""
    height, width = free.shape
    x, y = float(position[0]), float(position[1])
    _kernel_draw(zone, starts, x, y, float(keep_free), float(keep_grown), int(block), height, width,
                 free.reshape(-1), grown.reshape(-1), near.reshape(-1))
