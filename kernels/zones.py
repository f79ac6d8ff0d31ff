"""The obstacle zones drawn into the re-plan's grids (``sim/occupancy.py``) in one launch: every
zone's cells cleared in copies of the static grids, and the blocks they touch marked.

A zone's cells in row y are the run of columns ``occupancy.runs`` finds, by the same float64
arithmetic: the square of cell (x, y) comes within ``reach`` of a core box of half size (hx, hy) at
(cx, cy) when |x + 0.5 - cx| < hx + 0.5 + sqrt(reach^2 - e^2), e the row's distance to the box grown
by half a cell. Cells whose centres lie within ``keep`` px of the robot are left free (``spared``).
The zones run in parallel; two that share a cell both write 0 there, so the order does not matter.
32-bit integers only. This module never starts Taichi.
"""

import taichi as ti


@ti.kernel
def _kernel_draw(zone: ti.types.ndarray(dtype=ti.f64, ndim=2), px: ti.f64, py: ti.f64, keep_free: ti.f64,
                 keep_grown: ti.f64, block: ti.i32, height: ti.i32, width: ti.i32,
                 free: ti.types.ndarray(dtype=ti.u8, ndim=1), grown: ti.types.ndarray(dtype=ti.u8, ndim=1),
                 near: ti.types.ndarray(dtype=ti.u8, ndim=1)):
    stride = (width + block - 1) // block   # the grids are flat, row after row
    # zone[k]: cx, cy, hx, hy, the reach of a cell of free, that of grown
    for k, which in ti.ndrange(zone.shape[0], 2):
        cx, cy, hx, hy = zone[k, 0], zone[k, 1], zone[k, 2], zone[k, 3]
        reach = zone[k, 4 + which]
        keep = keep_free if which == 0 else keep_grown
        # Every bound is clamped to the grid as a float first: a zone far off the map casts safely.
        top = ti.cast(ti.min(ti.max(ti.floor(cy - hy - reach - 1.0), 0.0), height), ti.i32)
        bottom = ti.cast(ti.min(ti.max(ti.floor(cy + hy + reach) + 2.0, 0.0), height), ti.i32)
        for y in range(top, bottom):
            e = ti.max(ti.abs(ti.cast(y, ti.f64) + 0.5 - cy) - hy - 0.5, 0.0)
            room = reach * reach - e * e
            if room > 0:
                half_width = hx + 0.5 + ti.sqrt(room)
                first = ti.cast(ti.min(ti.max(ti.floor(cx - half_width - 0.5) + 1.0, 0.0), width), ti.i32)
                end = ti.cast(ti.min(ti.max(ti.ceil(cx + half_width - 0.5), 0.0), width), ti.i32)
                if which == 1 and first < end:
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


def draw(zone, position, keep_free: float, keep_grown: float, block: int, free, grown, near) -> None:
    """Each row of ``zone`` ((N, 6) float64: cx, cy, hx, hy, its reach in free, in grown) drawn into
    ``free`` and ``grown`` ((H, W) uint8) as 0, except within ``keep_free`` / ``keep_grown`` px of
    ``position``; ``near`` (coarse, uint8) set to 1 on each ``block`` x ``block`` block that holds a
    cell of a zone's reach in grown (spared or not)."""
    height, width = free.shape
    x, y = float(position[0]), float(position[1])
    _kernel_draw(zone, x, y, float(keep_free), float(keep_grown), int(block), height, width, free.reshape(-1),
                 grown.reshape(-1), near.reshape(-1))
