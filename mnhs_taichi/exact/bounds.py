"""The exact planner's two bounds from the grid: a lower bound on every path's length from the
fewest moves to the goal (the heuristic), and a path pulled tight through rows of free cells, the
grid route (the optimal run's bound from above, and on a map without holes the optimum itself).
See ``corners.shortest_path``."""

import math

import numpy as np

RUN_TREE_LIMIT = 1 << 19   # runs: up to this many, a map without holes finds its chain in the runs' tree
                           # (built once a map, in Python); beyond, from the grid path, which on such
                           # a map crosses the same chain once its loops are cut


def grid_bound(kernel, grid: np.ndarray, points: np.ndarray, goal: np.ndarray,
               beyond: float = math.inf) -> np.ndarray:
    """A lower bound (px) on the length of every path from each doubled point to the doubled cell
    centre ``goal``, from the fewest 8-moves D between their cells over the free cells
    (``kernel.steps_from``): inf where the goal cannot be reached at all.

    Why it holds. Take a shortest path: its bends are lattice points (convex corners), and its last
    end is a cell centre. Where a segment with offsets (a, b) runs, |a| >= |b|, each of its |a|
    columns holds a free cell it touches (on a grid line, the rule keeps one side free, and the same
    side all along, or the segment would pass a pinch), and the cells of two neighbouring columns
    are a king move apart: |a| - 1 moves. The last cell of one segment and the first of the next
    both touch the bend between them: one move more. So the path's cells are at most the sum of
    the |a|, no more than its length, in 8-moves apart: D <= L, and the bound takes D - 2, from the
    fewest steps of the cells touching a lattice point.

    ``beyond``: a length no path of interest reaches (the search's bound from above): the count
    stops there, and a point whose bound would pass it gets inf, which only prunes what the bound
    prunes anyway."""
    limit = math.floor(beyond + 2.0) + 1 if math.isfinite(beyond) else 2**31 - 1
    steps = kernel.steps_from(grid, (goal[1] // 2, goal[0] // 2), limit).astype(np.float64)
    steps[steps < 0] = np.inf
    x, y = points[:, 0], points[:, 1]
    odd = (x % 2 == 1) & (y % 2 == 1)   # a cell centre: its own cell; a lattice point: the four around it
    fewest = np.where(odd, steps[y // 2, x // 2],
                      np.minimum.reduce([steps[y // 2 - a, x // 2 - b] for a in (0, 1) for b in (0, 1)]))
    return np.maximum(fewest - 2.0, 0.0)


def grid_route(graph, free: np.ndarray, source, target, should_stop=None):
    """A path between the cell centres ``source`` and ``target`` from the grid: the chain of runs
    (rows of free cells, ``funnel.py``) between their cells, pulled tight through it
    (``funnel.pulled``), walked by the exact sight test, then pulled on where that rule sees past
    the runs (``taut.pull``). On a map without holes the chain is the runs' tree path (up to
    ``RUN_TREE_LIMIT`` runs); elsewhere it is the runs the compiled 8-connected grid A*'s path
    crosses. ``(vertices (K, 2) int64 doubled, length px, expanded)``, a path and so an upper bound
    on the optimum, ``expanded`` the grid search's count (0 on the tree); None where there is no
    path or an end is no cell centre.
    ``graph``: the ``corners.CornerGraph`` of ``free``; ``should_stop`` is polled by the search."""
    from kernels import corners as kernel
    from mnhs_taichi.exact.funnel import channel, pulled, tree_chain
    from mnhs_taichi.exact.taut import pull
    from mnhs_taichi.search.mnhs import mnhs_grid

    ends = graph.doubled([source, target])
    if not (ends % 2 == 1).all():
        return None
    cells = ((ends - 3) // 2)   # doubled centre 2 (c + 1) + 1 -> cell c
    label, expanded = graph.runs[0], 0
    if graph.simply_connected and len(graph.runs[1]) <= RUN_TREE_LIMIT:
        first, last = (int(label[y + 1, x + 1]) for x, y in cells.tolist())
        chain = tree_chain(graph.run_tree, first, last) if first >= 0 and last >= 0 else None
    else:
        found = mnhs_grid(free, tuple(cells[0]), tuple(cells[1]), alpha=1, connectivity=8,
                          interrupt=should_stop)
        chain = channel(label, np.asarray(found.path) + 1) if found.found else None
        expanded = found.expanded
    if chain is None:
        return None
    vertices = pulled(graph, chain, ends[0], ends[1])
    if not kernel.sight(graph.grid, graph.clearance, vertices[:-1], vertices[1:]).all():
        return None   # a segment the exact rule refuses (never expected): no bound from the grid
    shorter = pull(kernel, graph, vertices) if len(vertices) > 2 else None
    if shorter is not None:
        vertices = shorter
    return vertices, polyline_length(vertices), expanded


def polyline_length(vertices: np.ndarray) -> float:
    """The length (px) of the polyline through doubled ``vertices``, its segments summed in order as
    the corner search sums g."""
    length = 0.0
    for step in np.diff(vertices, axis=0).tolist():
        length += 0.5 * float(np.sqrt(float(step[0] * step[0] + step[1] * step[1])))
    return length
