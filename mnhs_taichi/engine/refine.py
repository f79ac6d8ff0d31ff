"""Tightening the EA's best path toward the exact any-angle optimum (a step beyond the paper).

A shortest collision-free path around polygonal obstacles bends only at their convex corners, which
on a grid map are lattice points. The EA lands its waypoints near those corners but, with a finite
budget, a few pixels off; this pass pulls the polyline taut like a string. Each round:

1. shortcut: join each waypoint to the farthest later one in line of sight;
2. cut every corner a-p-b into a-p1-p2-b as deep as line of sight allows (p1, p2 at most halfway
   to a and b, so cuts of neighbouring corners never cross): one waypoint that rounds both ends of
   a wall becomes two, and the string can wrap both corners;
3. slide waypoints toward the chord of their neighbours as far as line of sight allows;
4. move waypoints onto a nearby convex obstacle corner, offset ``CORNER_OFFSET`` px into free space,
   when that is shorter.

Steps 3 and 4 treat odd and even waypoints in turn, so each moves with its neighbours fixed. All
candidates of a step go to the kernel in one batch; every accepted move is then confirmed with the
float64 reference, so the result is a valid path and never longer than the input.
"""

import numpy as np

from mnhs_taichi.geometry import path_length, segments_blocked
from mnhs_taichi.maps.grid import convex_corners
from mnhs_taichi.maps.memo import per_grid
from mnhs_taichi.sight import Sight, confirmed_chain

# px off the corner. Small, since a maze path bends at a thousand corners and each costs up to
# 2 x this (2e-3 left maze512-1-0 at 1.0009 x the optimum, 1e-4 at 1.00005); not smaller, since the
# float32 kernel that proposes the moves must still see them free (1e-5: it refuses many; measured).
CORNER_OFFSET = 1e-4
_STEPS = 48
_CORNER_RADIUS = 3
_ROUNDS = 12
_TRIES = 3
_LOOKAHEAD = 128
_BLOCK = 16        # anchors whose windows one launch looks at
_TOLERANCE = 1e-6


def shortcut(sight: Sight, path: np.ndarray, lookahead: int = _LOOKAHEAD) -> np.ndarray:
    """Join each kept waypoint to the farthest later one in line of sight, keeping the ends (string
    pulling); the kernel proposes, float64 confirms. Consecutive waypoints must see each other.
    Each waypoint looks ahead at most ``lookahead`` waypoints (long maze routes have thousands).

    The kernel looks at the windows of ``_BLOCK`` waypoints from the walk's anchor in one launch (a
    maze route's thousand waypoints would be a thousand launches one by one), and again from where
    the walk leaves them: the same questions as one anchor at a time, far fewer launches. A backend
    with ``farthest_chain`` pulls the whole string in one call first; its skips are confirmed at once,
    and the windows take over from the first one float64 refuses."""
    kept, i = confirmed_chain(sight, path, lookahead)
    offsets = np.arange(2, lookahead + 2)
    reach, first = np.zeros(0, dtype=np.int64), 0
    while i < len(path) - 1:
        if not first <= i < first + len(reach):
            first, anchors = i, np.arange(i, min(i + _BLOCK, len(path)))
            row, later = np.nonzero(anchors[:, None] + offsets[None, :] < len(path))
            seen = np.zeros((len(anchors), lookahead), dtype=bool)
            if len(row):
                seen[row, later] = sight.segments(path[anchors[row]], path[anchors[row] + offsets[later]])
            # Each anchor's farthest seen waypoints first: its first _TRIES the float64 check accepts.
            seen = seen[:, ::-1]
            owners = np.repeat(np.arange(len(anchors)), lookahead)
            ahead = (anchors[:, None] + offsets[::-1][None, :]).ravel()
            choice = _confirmed(sight.free, seen.ravel(), owners, len(anchors),
                                lambda idx: [(path[anchors[owners[idx]]], path[ahead[idx]])])
            # Consecutive waypoints of a valid path see each other.
            reach = np.where(choice >= 0, ahead[np.maximum(choice, 0)], anchors + 1)
        j = int(reach[i - first])
        kept.append(j)
        i = j
    return path[kept]


def _confirmed(free, ok: np.ndarray, owners: np.ndarray, rows: int, segments) -> np.ndarray:
    """For each of ``rows`` rows, the index of its first kernel-approved candidate (``ok`` (M,), the
    rows ``owners`` (M,) in order) among the first ``_TRIES`` that the float64 check also accepts, or
    -1: every row's tries checked in one pass. ``segments(idx)`` gives the segments candidate ``idx``
    must have free, as (start (len(idx), 2), end) pairs."""
    tried = np.flatnonzero(ok)
    group = owners[tried]
    tried = tried[np.arange(len(tried)) - np.searchsorted(group, group) < _TRIES]
    passed = np.ones(len(tried), dtype=bool)
    for a, b in segments(tried):
        passed &= ~segments_blocked(free, a, b)
    choice = np.full(rows, -1)
    first_rows, first = np.unique(owners[tried[passed]], return_index=True)
    choice[first_rows] = tried[passed][first]
    return choice


def _cut_all(sight: Sight, path: np.ndarray) -> np.ndarray:
    inner = np.arange(1, len(path) - 1)
    if len(inner) == 0:
        return path
    depths = np.linspace(0.5, 0.0, _STEPS)[:-1]
    a, p, b = path[inner - 1], path[inner], path[inner + 1]
    p1 = p[:, None] + depths[None, :, None] * (a - p)[:, None]
    p2 = p[:, None] + depths[None, :, None] * (b - p)[:, None]
    p1, p2 = p1.reshape(-1, 2), p2.reshape(-1, 2)
    ok = sight.segments(p1, p2)
    choice = _confirmed(sight.free, ok, np.repeat(np.arange(len(inner)), len(depths)), len(inner),
                        lambda idx: [(p1[idx], p2[idx])])
    out = [path[0]]
    for n, m in enumerate(choice.tolist()):
        out.extend([p[n]] if m < 0 else [p1[m], p2[m]])
    out.append(path[-1])
    return np.asarray(out)


def _slide_all(sight: Sight, path: np.ndarray, inner: np.ndarray) -> None:
    """Move path[i] (i in ``inner``, none adjacent) toward its neighbours' chord, in place."""
    steps = np.linspace(1.0, 0.0, _STEPS)[:-1]
    a, p, b = path[inner - 1], path[inner], path[inner + 1]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
    target = a + t[:, None] * ab
    q = p[:, None] + steps[None, :, None] * (target - p)[:, None]
    flat = q.reshape(-1, 2)
    ends_a = np.repeat(a, len(steps), axis=0)
    ends_b = np.repeat(b, len(steps), axis=0)
    ok = sight.segments(ends_a, flat) & sight.segments(flat, ends_b)
    choice = _confirmed(sight.free, ok, np.repeat(np.arange(len(inner)), len(steps)), len(inner),
                        lambda idx: [(ends_a[idx], flat[idx]), (flat[idx], ends_b[idx])])
    moved = choice >= 0
    path[inner[moved]] = flat[choice[moved]]


def _corner_table(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every inner lattice point (x, y), 1 <= x < W, 1 <= y < H, at [y - 1, x - 1]: whether it
    is a convex obstacle corner (``grid.convex_corners``) and the offset direction away from its
    blocked cell."""
    height, width = free.shape
    toward = convex_corners(free)[1:height, 1:width]
    return (toward != 0).any(axis=-1), -toward.astype(np.float64)


def _corners_near(table, shape, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex obstacle corners (lattice points with one blocked cell of four) within a few px of
    each of ``points`` (K, 2), each offset diagonally away from its blocked cell (``table``:
    :func:`_corner_table`): ``(owners (M,), corners (M, 2))``, each point's in its window's row-major
    order."""
    height, width = shape
    centre = np.rint(points).astype(np.int64)
    reach = np.arange(-_CORNER_RADIUS, _CORNER_RADIUS + 1)
    x = centre[:, :1, None] + reach[None, None, :]            # (K, 1, w)
    y = centre[:, 1:, None] + reach[None, :, None]            # (K, w, 1)
    inside = (x >= 1) & (x <= width - 1) & (y >= 1) & (y <= height - 1)
    x, y = np.broadcast_arrays(np.clip(x, 1, width - 1), np.clip(y, 1, height - 1))
    owners, row, col = np.nonzero(inside & table[0][y - 1, x - 1])
    cx, cy = x[owners, row, col], y[owners, row, col]
    corners = np.stack([cx, cy], axis=-1).astype(np.float64) + CORNER_OFFSET * table[1][cy - 1, cx - 1]
    return owners, corners


def _snap_all(sight: Sight, path: np.ndarray, inner: np.ndarray, table) -> None:
    """Move path[i] onto the nearby offset corner that shortens a-p-b most, in place (the shortest
    of each point's corners tried first, ties in window order)."""
    owners, corners = _corners_near(table, sight.free.shape, path[inner])
    p, a, b = path[inner], path[inner - 1], path[inner + 1]
    current = np.hypot(*(p - a).T) + np.hypot(*(b - p).T)
    lengths = np.hypot(*(corners - a[owners]).T) + np.hypot(*(b[owners] - corners).T)
    order = np.lexsort((lengths, owners))
    owners, q, lengths = owners[order], corners[order], lengths[order]
    better = lengths < current[owners] - 1e-12
    owners, q = owners[better], q[better]
    if not len(q):
        return
    a, b = path[inner[owners] - 1], path[inner[owners] + 1]
    ok = sight.segments(a, q) & sight.segments(q, b)
    choice = _confirmed(sight.free, ok, owners, len(inner), lambda idx: [(a[idx], q[idx]), (q[idx], b[idx])])
    moved = choice >= 0
    path[inner[moved]] = q[choice[moved]]


def refine(sight: Sight, path: np.ndarray, rounds: int = _ROUNDS, accept=None) -> np.ndarray:
    """A taut version of the free polyline ``path`` (K, 2) px on ``sight.free``: same ends, never
    longer, still free by the float64 reference.

    Corner cuts take the pieces of a free segment to be free. Where a segment grazes an obstacle
    corner to within rounding, a piece can fail the float64 check although the segment passed; so
    with ``accept`` (the caller's float64 check of a whole path) the latest round whose result it
    accepts is returned, and the input path if none is."""
    path = np.asarray(path, dtype=np.float64)
    if len(path) <= 2:
        return path
    rounds_done = [path]
    table = per_grid("corner table", sight.free, _corner_table)
    path = shortcut(sight, path)
    for _ in range(rounds):
        before = path_length(path)
        path = _cut_all(sight, path)
        for parity in (1, 2):
            inner = np.arange(parity, len(path) - 1, 2)
            if len(inner):
                _slide_all(sight, path, inner)
                _snap_all(sight, path, inner, table)
        path = shortcut(sight, path)
        rounds_done.append(path.copy())
        if before - path_length(path) < _TOLERANCE * max(before, 1.0):
            break
    if accept is None:
        return path
    return next((done for done in reversed(rounds_done) if accept(done)), rounds_done[0])
