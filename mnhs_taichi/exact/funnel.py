"""The shortest path through the rows of free cells a grid path crosses: the funnel algorithm, in
exact integers.

A *run* is a maximal stretch of free cells in one row: a rectangle, so convex. A grid path (the
compiled A*'s, 8-connected) crosses a chain of runs, each step to a run of the next row that
overlaps it, and the overlap is a segment, a *portal*. The shortest path from the start through
the portals in turn to the goal is the string pulled tight in that channel (Lee and Preparata 1984,
here in the "simple stupid funnel" form): it bends only at portal ends, lattice points, so every
test is an integer cross product, exact. It stays in the channel's runs, so it is free (the caller
still walks every segment by the exact rule), and its length bounds the optimum from above.

Where the free space has no holes, two runs of one row never lie on a cycle of overlapping runs (an
obstacle between them would be enclosed), so the runs form a tree, every path from start to goal
crosses the same chain of them, and the funnel's path is the optimum itself; ``corners.shortest_path``
takes it after ``taut.is_taut`` has confirmed it (a locally shortest path, ``taut.py``).
"""

import numpy as np


def runs(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The runs of a padded ``grid`` (uint8, 1 = free, an obstacle border): ``(label, row, first,
    end)``, ``label`` (H, W) int64 each free cell's run (-1 on obstacles), then each run's row and
    its columns [first, end)."""
    free = grid.astype(bool)
    starts = free & ~np.pad(free, ((0, 0), (1, 0)))[:, :-1]
    label = np.where(free, np.cumsum(starts.ravel()).reshape(free.shape) - 1, -1)
    ends = free & ~np.pad(free, ((0, 0), (0, 1)))[:, 1:]
    row, first = np.divmod(np.flatnonzero(starts), grid.shape[1])
    end = np.flatnonzero(ends) % grid.shape[1] + 1
    return label, row, first, end


def channel(label: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The runs (R,) the padded cells (K, 2) (x, y) of a grid path cross, in order, with every loop
    (a run left and later entered again) cut out: a simple chain, each run overlapping the next."""
    crossed = label[cells[:, 1], cells[:, 0]]
    chain, at = [], {}
    for run in crossed[np.r_[True, crossed[1:] != crossed[:-1]]].tolist():
        if run in at:   # back in a run already passed: the stretch between is a loop
            for dropped in chain[at[run] + 1:]:
                del at[dropped]
            del chain[at[run] + 1:]
        else:
            at[run] = len(chain)
            chain.append(run)
    return np.array(chain, dtype=np.int64)


def portals(chain: np.ndarray, rows: np.ndarray, first: np.ndarray, end: np.ndarray):
    """The overlaps of consecutive runs of ``chain`` (``rows`` each run's row) in the doubled padded
    coordinates of ``corners.CornerGraph`` (padded cell (r, c) is the square [2c, 2c + 2] x
    [2r, 2r + 2]): ``(left, right)``, each (R - 1, 2) int64, ``left`` the end counter-clockwise of
    the direction of travel."""
    a, b = chain[:-1], chain[1:]
    down = rows[b] > rows[a]                       # travel toward +y
    y = 2 * np.maximum(rows[a], rows[b])
    low = 2 * np.maximum(first[a], first[b])
    high = 2 * np.minimum(end[a], end[b])
    left_x = np.where(down, low, high)             # heading +y, counter-clockwise is -x
    right_x = np.where(down, high, low)
    return np.stack([left_x, y], axis=1), np.stack([right_x, y], axis=1)


def _cross(o, a, b) -> int:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def funnel(start, goal, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The shortest path (K, 2) int64 from the doubled point ``start`` through the portals
    ``(left[i], right[i])`` in order to ``goal``, no three consecutive vertices on one line."""
    start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    lefts = [start] + [tuple(p) for p in left.tolist()] + [goal]
    rights = [start] + [tuple(p) for p in right.tolist()] + [goal]
    path = [start]
    apex, lp, rp = start, start, start
    li = ri = 0
    i = 1
    while i < len(lefts):
        left_i, right_i = lefts[i], rights[i]
        bend = None
        if _cross(apex, rp, right_i) >= 0:                 # the right side closes in (or holds)
            if apex == rp or _cross(apex, lp, right_i) < 0:
                rp, ri = right_i, i
            else:                                          # it crosses the left side: a bend there
                bend = (lp, li)
        if bend is None and _cross(apex, lp, left_i) <= 0:  # the left side closes in (or holds)
            if apex == lp or _cross(apex, rp, left_i) > 0:
                lp, li = left_i, i
            else:
                bend = (rp, ri)
        if bend is None:
            i += 1
            continue
        apex, at = bend
        path.append(apex)
        lp, rp, li, ri = apex, apex, at, at
        i = at + 1
    path.append(goal)
    return _straightened(path)


def _straightened(points: list) -> np.ndarray:
    """``points`` without repeats and without the middle one of three on a line going on."""
    kept = [points[0]]
    for p in points[1:]:
        if p == kept[-1]:
            continue
        if len(kept) >= 2 and _cross(kept[-2], kept[-1], p) == 0 and (
                (kept[-1][0] - kept[-2][0]) * (p[0] - kept[-1][0])
                + (kept[-1][1] - kept[-2][1]) * (p[1] - kept[-1][1]) > 0):
            kept[-1] = p
            continue
        kept.append(p)
    return np.array(kept, dtype=np.int64).reshape(-1, 2)


def pulled(graph, cells: np.ndarray, start, goal) -> np.ndarray:
    """The shortest path (K, 2) int64 doubled between the doubled points ``start`` and ``goal``
    through the runs of ``graph`` (``corners.CornerGraph``) that the grid path ``cells`` (K, 2)
    (x, y, unpadded) crosses, its first and last cells theirs."""
    label, rows, first, end = graph.runs
    chain = channel(label, np.asarray(cells, dtype=np.int64) + 1)
    left, right = portals(chain, rows, first, end)
    return funnel(start, goal, left, right)
