"""A blocked plan mended by the compiled grid search: what the warm re-planner answers with when its
EA finds nothing that holds.

The stretch of the plan that the zones (or the map) block is searched around on the grid, in a
window a little larger than that stretch, then in larger windows, at last on the whole map, so the
repair finds a way whenever the grid has one. The detour, pulled taut, is spliced into the plan, and
the whole is checked exactly (``Problem.accepts``) before it is returned.
"""

import numpy as np

from mnhs_taichi.geometry import segments_blocked, validate_path
from mnhs_taichi.geometry.polyline import nearest_segment
from mnhs_taichi.maps.grid import coarse_grid
from mnhs_taichi.search.mnhs import mnhs_grid
from mnhs_taichi.sight import TaichiSight, confirmed_chain

MARGINS = (24.0, 96.0)   # px around the blocked stretch, before the whole map
COARSE = 4               # px a cell of the first search in each box


def ahead_of(plan: np.ndarray, source: np.ndarray) -> np.ndarray:
    """``plan`` from the point ``source`` on: ``source``, then the waypoints after the segment
    nearest to it."""
    if len(plan) < 2:
        return np.vstack([source, plan[-1:]])
    return np.vstack([source, plan[nearest_segment(plan, source)[0] + 1:]])


def repair(problem, plan: np.ndarray | None) -> np.ndarray | None:
    """A path from the problem's ``source`` to its ``target`` that follows ``plan`` where it is still
    free and goes round on the grid where it is not (the whole route by the grid without a plan);
    None where the grid has no way."""
    route = ahead_of(np.asarray(plan, dtype=np.float64), problem.source) if plan is not None and len(plan) else None
    if route is None or not np.array_equal(route[-1], problem.target):
        route = np.vstack([problem.source, problem.target])
    blocked = np.flatnonzero(segments_blocked(problem.grown, route[:-1], route[1:]))
    if not len(blocked):
        return route
    first, last = int(blocked[0]), int(blocked[-1]) + 1   # route[first] .. route[last] is what must change
    grown = problem.grown
    while first > 0 and not _free(grown, route[first]):
        first -= 1
    while last < len(route) - 1 and not _free(grown, route[last]):
        last += 1
    if not (_free(grown, route[first]) and _free(grown, route[last])):
        return None
    stretch = route[first:last + 1]
    for margin in (*MARGINS, None):
        detour = _search(grown, route[first], route[last], stretch, margin)
        if detour is None:
            continue
        path = np.vstack([route[:first + 1], taut(problem, np.vstack([route[first], detour, route[last]])),
                          route[last:]])
        path = path[np.r_[True, np.any(np.diff(path, axis=0) != 0, axis=1)]]   # no repeated points
        if problem.accepts(path):
            return path
    return None


def _sees(problem, segment: np.ndarray) -> bool:
    """Line of sight on the grown grid (every point of a free grown cell keeps the robot's radius):
    the cheap test of the stretches; the whole path then passes ``Problem.accepts``."""
    return validate_path(problem.grown, segment)


def _free(grown: np.ndarray, point) -> bool:
    x, y = int(np.floor(point[0])), int(np.floor(point[1]))
    return 0 <= y < grown.shape[0] and 0 <= x < grown.shape[1] and bool(grown[y, x])


def _search(grown: np.ndarray, a, b, stretch: np.ndarray, margin: float | None) -> np.ndarray | None:
    """Waypoints (K, 2) px of a free route from a's cell to b's inside the box of ``stretch`` grown by
    ``margin`` px (None: the whole map): the compiled grid A* on the box at ``COARSE`` px a cell first
    (a coarse cell free only when all its cells are, as the seed search's; a sixteenth of the cells),
    then, where that finds nothing, on the box's own cells."""
    height, width = grown.shape
    if margin is None:
        x0, y0, x1, y1 = 0, 0, width, height
    else:
        low, high = stretch.min(axis=0) - margin, stretch.max(axis=0) + margin
        x0, y0 = max(int(low[0]), 0), max(int(low[1]), 0)
        x1, y1 = min(int(high[0]) + 1, width), min(int(high[1]) + 1, height)
    box, origin = grown[y0:y1, x0:x1], np.array([x0, y0], dtype=np.float64)
    for factor in (COARSE, 1):
        cells = coarse_grid(box, factor) if factor > 1 else box
        ends = [_end_cell(grown, cells, factor, origin, p) for p in (a, b)]
        if None in ends:
            continue
        found = mnhs_grid(cells, ends[0], ends[1], alpha=1, connectivity=8)
        if found.found:
            return (found.path.astype(np.float64) + 0.5) * factor + origin
    return None


def _end_cell(grown: np.ndarray, cells: np.ndarray, factor: int, origin: np.ndarray, point) -> tuple[int, int] | None:
    """The cell (x, y) of ``cells`` (``factor`` px a cell, from ``origin``) to start a search at
    ``point``: its own; on a coarse grid, where that is not free, the nearest free one of the 5 x 5
    around it whose centre ``point`` sees on ``grown``; None when there is none."""
    x, y = (int(np.floor(point[0] - origin[0])) // factor, int(np.floor(point[1] - origin[1])) // factor)
    if cells[y, x] or factor == 1:
        return (x, y) if cells[y, x] else None
    rows, cols = np.mgrid[max(y - 2, 0):min(y + 3, cells.shape[0]), max(x - 2, 0):min(x + 3, cells.shape[1])]
    free = cells[rows, cols]
    rows, cols = rows[free], cols[free]
    centres = (np.stack([cols, rows], axis=1) + 0.5) * factor + origin
    for k in np.argsort(np.hypot(*(centres - point).T), kind="stable"):
        if validate_path(grown, np.array([point, centres[k]])):
            return int(cols[k]), int(rows[k])
    return None


def taut(problem, points: np.ndarray) -> np.ndarray:
    """``points`` with every waypoint dropped that the path can skip, greedily from the first: from
    each kept point, the farthest later point in sight, confirmed by the exact check (the next point
    is always taken). The Taichi line of sight pulls the whole string in one launch (each kept
    point looks from the last point back); its steps are then checked exactly at once, and from the
    first that fails, each kept point's later points go to the kernel in one launch, the farthest
    seen first until one passes."""
    sight = TaichiSight.for_problem(problem)   # its grid is the problem's grown one
    chain, anchor = confirmed_chain(sight, points)
    last = len(points) - 1
    if anchor == last:
        return points[chain]
    kept = list(points[chain])
    while anchor < last:
        ahead = points[anchor + 1:]
        seen = np.flatnonzero(sight.segments(np.broadcast_to(points[anchor], ahead.shape), ahead))
        reach = anchor + 1
        for k in seen[::-1]:
            if k == 0 or _sees(problem, points[[anchor, anchor + 1 + k]]):
                reach = anchor + 1 + int(k)
                break
        kept.append(points[reach])
        anchor = reach
    return np.asarray(kept)
