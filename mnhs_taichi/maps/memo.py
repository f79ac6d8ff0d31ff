"""What a planner works out from a grid alone, kept for the next run on the same grid: a study's or a
benchmark's queries on one map, or a user's, pay for it once, as a navigation mesh is built once per
map. Kept by kind for the last ``KEEP`` grids, found again by the grid's bytes (a 16-byte BLAKE2b
digest: 0.05 ms for a 512 x 512 grid), so a changed grid is never answered from an old one."""

import hashlib
from collections.abc import Callable

import numpy as np

KEEP = 2   # grids kept per kind
_KEPT: dict = {}


def per_grid(kind: str, free: np.ndarray, make: Callable[[np.ndarray], object]):
    """``make(free)`` for the bool grid ``free``, or what it gave for the same ``kind`` and grid before.
    What is kept is shared by every caller: they only read it."""
    free = np.ascontiguousarray(free, dtype=bool)
    key = (kind, free.shape, hashlib.blake2b(np.packbits(free).tobytes(), digest_size=16).digest())
    value = _KEPT.pop(key, None)
    if value is None:
        value = make(free)
    _KEPT[key] = value
    for old in [k for k in _KEPT if k[0] == kind][:-KEEP]:
        del _KEPT[old]
    return value


def forget() -> None:
    """Drop everything kept (a test that times or compares a first run)."""
    _KEPT.clear()
