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
obstacle between them would be enclosed), so the runs form a tree (:func:`run_tree`), every path
from start to goal crosses the same chain of them (:func:`tree_chain`, no grid search needed), and
the funnel's path is the optimum itself; ``corners.shortest_path`` takes it after ``taut.is_taut``
has confirmed it (a locally shortest path, ``taut.py``). The funnel runs as a kernel
(``kernels/funnel.py``); :func:`funnel` is its reference in Python.
"""

import numpy as np


def runs(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The runs of a padded ``grid`` (uint8, 1 = free, an obstacle border): ``(label, row, first,
    end)``, ``label`` (H, W) int32 each free cell's run (-1 on obstacles), then each run's row and
    its columns [first, end)."""
    free = grid.astype(bool)
    starts = free & ~np.pad(free, ((0, 0), (1, 0)))[:, :-1]
    label = np.cumsum(starts.ravel(), dtype=np.int32).reshape(free.shape) - 1
    label[~free] = -1
    ends = free & ~np.pad(free, ((0, 0), (0, 1)))[:, 1:]
    row, first = np.divmod(np.flatnonzero(starts), grid.shape[1])
    end = np.flatnonzero(ends) % grid.shape[1] + 1
    return label, row, first, end


def overlaps(row: np.ndarray, first: np.ndarray, end: np.ndarray, width: int):
    """Every pair ``(a, b)`` of runs that share a column, ``b`` in the row below ``a``'s (runs that
    only touch at a corner do not: the corner rule closes that point)."""
    starts, ends = row * width + first, row * width + end   # both increase with the run
    below = (row + 1) * width
    lo = np.searchsorted(ends, below + first, side="right")   # the first run below ending past a's start
    hi = np.searchsorted(starts, below + end, side="left")    # past the last one starting before a's end
    count = np.maximum(hi - lo, 0)
    a = np.repeat(np.arange(len(row)), count)
    b = np.arange(len(a)) - np.repeat(np.cumsum(count) - count, count) + np.repeat(lo, count)
    return a, b


def run_tree(row: np.ndarray, first: np.ndarray, end: np.ndarray, width: int) -> tuple[list, list]:
    """``(parent, depth)`` of each run in a breadth-first forest of the runs, two joined where they
    share a column: on a map without holes this is the runs' own graph, a tree per free region."""
    a, b = overlaps(row, first, end, width)
    tail, head = np.concatenate([a, b]), np.concatenate([b, a])
    heads = head[np.argsort(tail, kind="stable")].tolist()
    offsets = np.concatenate([[0], np.cumsum(np.bincount(tail, minlength=len(row)))]).tolist()
    parent, depth = [-1] * len(row), [-1] * len(row)
    for root in range(len(row)):
        if depth[root] >= 0:
            continue
        depth[root] = 0
        queue = [root]
        for node in queue:   # the list grows as it is read
            for other in heads[offsets[node]:offsets[node + 1]]:
                if depth[other] < 0:
                    depth[other] = depth[node] + 1
                    parent[other] = node
                    queue.append(other)
    return parent, depth


def tree_chain(tree: tuple[list, list], a: int, b: int) -> np.ndarray | None:
    """The runs from run ``a`` to run ``b`` along the forest ``tree`` (:func:`run_tree`), or None
    where they lie in two regions."""
    parent, depth = tree
    up, down = [a], [b]
    while depth[up[-1]] > depth[down[-1]]:
        up.append(parent[up[-1]])
    while depth[down[-1]] > depth[up[-1]]:
        down.append(parent[down[-1]])
    while up[-1] != down[-1]:
        if parent[up[-1]] < 0:
            return None
        up.append(parent[up[-1]])
        down.append(parent[down[-1]])
    return np.array(up + down[-2::-1], dtype=np.int64)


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
    ``(left[i], right[i])`` in order to ``goal``, no three consecutive vertices on one line: the
    reference the kernel (``kernels/funnel.py``) is tested against, step for step."""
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
    return straightened(np.array(path, dtype=np.int64))


def straightened(points: np.ndarray) -> np.ndarray:
    """``points`` (K, 2) int64 without repeats and without the inner points of a straight stretch
    (where the path goes on along one line; a point where it turns back stays)."""
    points = points[np.r_[True, (np.diff(points, axis=0) != 0).any(axis=1)]]
    if len(points) < 3:
        return points
    into, out = points[1:-1] - points[:-2], points[2:] - points[1:-1]
    cross = into[:, 0] * out[:, 1] - into[:, 1] * out[:, 0]
    onward = (into * out).sum(axis=1) > 0
    return points[np.r_[True, (cross != 0) | ~onward, True]]


def pulled(graph, chain: np.ndarray, start, goal) -> np.ndarray:
    """The shortest path (K, 2) int64 doubled between the doubled points ``start`` and ``goal``
    through the runs ``chain`` of ``graph`` (``corners.CornerGraph``), the first ``start``'s and the
    last ``goal``'s, each overlapping the next (:func:`channel`, :func:`tree_chain`)."""
    from kernels import funnel as kernel

    _, rows, first, end = graph.runs
    left, right = portals(chain, rows, first, end)
    ends = np.asarray([start, goal], dtype=np.int64).reshape(2, 1, 2)
    left, right = (np.concatenate([ends[0], side, ends[1]]) for side in (left, right))
    return straightened(kernel.funnel(left, right))
