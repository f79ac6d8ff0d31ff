"""Tightening the EA's best path toward the exact any-angle optimum (a step beyond the paper).

A shortest collision-free path around polygonal obstacles bends only at their convex corners, which
on a grid map are lattice points. The EA lands its waypoints near those corners but, with a finite
budget, a few pixels off; this pass pulls the polyline taut like a string:

1. drop every waypoint whose neighbours see each other;
2. cut each corner a-p-b into a-p1-p2-b as deep as line of sight allows, so one waypoint that
   rounds both ends of a wall becomes two (the string can then wrap both corners);
3. slide each waypoint toward the chord of its neighbours as far as line of sight allows (a batch
   of candidates through the kernel, the winner confirmed by the float64 reference);
4. try each convex obstacle corner near a waypoint, offset by ``CORNER_OFFSET`` px into free space.

Every accepted move is checked with the float64 reference, so the result is always a valid path
and never longer than the input. The planner runs it on the EA's final best path only.
"""

import numpy as np

from mnhs_taichi.geometry import path_length, segment_blocked
from mnhs_taichi.visibility import LineOfSight

CORNER_OFFSET = 2e-3
_SLIDE_STEPS = 48
_CORNER_RADIUS = 3
_ROUNDS = 12


def _free(free, a, b) -> bool:
    return not segment_blocked(free, a, b)


def shortcut(free: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Drop waypoints that the path can skip (exact check), keeping the ends."""
    kept = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not _free(free, path[i], path[j]):
            j -= 1
        kept.append(path[j])
        i = j
    return np.asarray(kept)


def _slide(sight: LineOfSight, a: np.ndarray, p: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Move p toward its nearest point on chord a-b as far as both segments stay free."""
    free = sight.free
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
    target = a + t * ab
    lo, hi = 0.0, 1.0
    for _ in range(2):
        steps = np.linspace(hi, lo, _SLIDE_STEPS)
        q = p + steps[:, None] * (target - p)
        ok = sight.segments(np.repeat(a[None], len(q), 0), q) & sight.segments(q, np.repeat(b[None], len(q), 0))
        hits = np.flatnonzero(ok)
        if len(hits) == 0:
            break
        first = hits[0]
        lo = steps[first]
        if first == 0:
            break
        hi = steps[first - 1]
    for s in (lo, lo * 0.5, 0.0):
        q = p + s * (target - p)
        if s == 0.0 or (_free(free, a, q) and _free(free, q, b)):
            return q
    return p


def _cut(sight: LineOfSight, a: np.ndarray, p: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The deepest free cut of corner a-p-b: (p1, p2) on p-a and p-b, or None. The cut path is
    shorter by the triangle inequality, and a-p1, p2-b are parts of free segments."""
    depths = np.linspace(0.5, 0.0, _SLIDE_STEPS)[:-1]
    p1 = p + depths[:, None] * (a - p)
    p2 = p + depths[:, None] * (b - p)
    for k in np.flatnonzero(sight.segments(p1, p2))[:2]:
        if _free(sight.free, p1[k], p2[k]):
            return np.stack([p1[k], p2[k]])
    return None


def _corners_near(free: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Convex obstacle corners (lattice points with one blocked cell of four) within a few px of p,
    each offset diagonally away from its blocked cell."""
    height, width = free.shape
    cx, cy = int(round(p[0])), int(round(p[1]))
    xs = np.arange(max(1, cx - _CORNER_RADIUS), min(width - 1, cx + _CORNER_RADIUS) + 1)
    ys = np.arange(max(1, cy - _CORNER_RADIUS), min(height - 1, cy + _CORNER_RADIUS) + 1)
    if len(xs) == 0 or len(ys) == 0:
        return np.zeros((0, 2))
    X, Y = np.meshgrid(xs, ys)
    # The four cells around lattice point (X, Y): up-left, up-right, down-left, down-right.
    quad = np.stack([free[Y - 1, X - 1], free[Y - 1, X], free[Y, X - 1], free[Y, X]], axis=-1)
    convex = (~quad).sum(axis=-1) == 1
    blocked = np.argmax(~quad, axis=-1)
    away = np.array([[1, 1], [-1, 1], [1, -1], [-1, -1]], dtype=np.float64)[blocked]
    points = np.stack([X, Y], axis=-1).astype(np.float64) + CORNER_OFFSET * away
    return points[convex]


def _snap(free: np.ndarray, a: np.ndarray, p: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The nearby offset corner that shortens a-p-b most while staying free, else p."""
    best, best_len = p, np.hypot(*(p - a)) + np.hypot(*(b - p))
    candidates = _corners_near(free, p)
    if len(candidates) == 0:
        return p
    lengths = np.hypot(*(candidates - a).T) + np.hypot(*(b - candidates).T)
    for k in np.argsort(lengths):
        if lengths[k] >= best_len - 1e-12:
            break
        q = candidates[k]
        if _free(free, a, q) and _free(free, q, b):
            return q
    return best


def refine(sight: LineOfSight, path: np.ndarray, rounds: int = _ROUNDS) -> np.ndarray:
    """A taut version of the free polyline ``path`` (K, 2) px on ``sight.free``: same ends, never
    longer, still free by the float64 reference."""
    free = sight.free
    path = np.asarray(path, dtype=np.float64)
    if len(path) <= 2:
        return path
    path = shortcut(free, path)
    for _ in range(rounds):
        before = path_length(path)
        cut = [path[0]]
        for i in range(1, len(path) - 1):
            pair = _cut(sight, cut[-1], path[i], path[i + 1])
            cut.extend([path[i]] if pair is None else pair)
        path = np.asarray(cut + [path[-1]])
        for i in range(1, len(path) - 1):
            a, b = path[i - 1], path[i + 1]
            p = _slide(sight, a, path[i], b)
            path[i] = _snap(free, a, p, b)
        path = shortcut(free, path)
        if before - path_length(path) < 1e-9 * max(before, 1.0):
            break
    return path
