"""The adapter of ``kernels/zones.py``: obstacle zones drawn into grids by one kernel launch on the
CPU backend (``sim/occupancy.py`` draws the same cells by numpy elsewhere)."""

import numpy as np


def compiled() -> bool:
    """Draw by the kernel? Taichi running (or started here) on the CPU backend."""
    from mnhs_taichi.runtime import on_cpu

    return on_cpu()


def draw_zones(table: np.ndarray, starts: np.ndarray, position, keep_free: float, keep_grown: float,
               block: int, free: np.ndarray, grown: np.ndarray, near: np.ndarray) -> None:
    """Each row of ``table`` ((N, 6): cx, cy, hx, hy, its reach in ``free``, in ``grown``) drawn into
    the (H, W) bool grids ``free`` and ``grown`` as False, except within ``keep_free`` / ``keep_grown``
    px of ``position``; ``near`` (bool, a cell per ``block`` x ``block`` block) set True on each block
    that holds a cell of a zone's reach in ``grown``. In place. The rows ``starts[g]`` to
    ``starts[g + 1] - 1`` are drawn together (the copies of one obstacle, which overlap)."""
    from kernels import zones as kernel

    kernel.draw(np.ascontiguousarray(table, dtype=np.float64), np.asarray(starts, dtype=np.int32), position,
                keep_free, keep_grown, block, free.view(np.uint8), grown.view(np.uint8), near.view(np.uint8))
