"""The exact planner's two bounds from the grid: a lower bound on every path's length from the
fewest 8-moves to the goal (the heuristic), and the length of the compiled grid A*'s path pulled
taut (the optimal run's bound from above). See ``corners.shortest_path``."""

import math

import numpy as np


def grid_bound(kernel, grid: np.ndarray, points: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """A lower bound (px) on the length of every path from each doubled point to the doubled cell
    centre ``goal``, from the fewest 8-moves D between their cells (``kernel.steps_from``): inf
    where the goal cannot be reached at all.

    Why it holds: follow a path of length L and count the grid lines it crosses. Each crossing (or
    two at once, at a lattice point) moves it into a neighbouring cell, so there are at least D of
    them; a segment crosses at most |dx| + |dy| <= sqrt(2) times its length of them, and the ends,
    a lattice point and a cell centre, add at most one more. So L >= (D - 1) / sqrt(2); the bound
    takes D - 2, and the fewest steps of the cells touching a lattice point."""
    steps = kernel.steps_from(grid, (goal[1] // 2, goal[0] // 2)).astype(np.float64)
    steps[steps < 0] = np.inf
    x, y = points[:, 0], points[:, 1]
    odd = (x % 2 == 1) & (y % 2 == 1)   # a cell centre: its own cell; a lattice point: the four around it
    fewest = np.where(odd, steps[y // 2, x // 2],
                      np.minimum.reduce([steps[y // 2 - a, x // 2 - b] for a in (0, 1) for b in (0, 1)]))
    return np.maximum(fewest - 2.0, 0.0) / math.sqrt(2.0)


def pulled_grid_length(graph, free: np.ndarray, source, target, should_stop=None, window: int = 48) -> float:
    """The length (px) of the compiled 8-connected grid path between the cells of the cell centres
    ``source`` and ``target``, pulled taut greedily with the exact sight test: an upper bound on the
    optimum that the optimal run starts from (inf where there is no grid path, or an end is no
    cell centre). ``graph``: the ``corners.CornerGraph`` of ``free``; ``window``: how many points ahead
    one launch looks (where it sees them all, the pulled path keeps a point there: a bound a little
    looser, for less work). ``should_stop`` is polled by the search."""
    from kernels import corners as kernel
    from mnhs_taichi.search.mnhs import mnhs_grid

    ends = graph.doubled([source, target])
    if not (ends % 2 == 1).all():
        return math.inf
    cells = ((ends - 3) // 2)   # doubled centre 2 (c + 1) + 1 -> cell c
    found = mnhs_grid(free, tuple(cells[0]), tuple(cells[1]), alpha=1, connectivity=8, interrupt=should_stop)
    if not found.found:
        return math.inf
    points = graph.doubled(np.asarray(found.path, dtype=np.float64) + 0.5)
    anchor, length = 0, 0.0
    while anchor < len(points) - 1:
        ahead = np.arange(anchor + 1, min(len(points), anchor + 1 + window))
        seen = kernel.sight(graph.grid, graph.clearance, np.repeat(points[anchor:anchor + 1], len(ahead), axis=0),
                            points[ahead])
        blocked = np.flatnonzero(~seen)
        if len(blocked) and blocked[0] == 0:
            return math.inf   # a grid step the exact rule refuses (never expected): no bound from the grid
        reached = int(ahead[blocked[0] - 1] if len(blocked) else ahead[-1])
        length += 0.5 * float(np.hypot(*(points[reached] - points[anchor])))
        anchor = reached
    return length
