"""Theta* (Daniel, Nash, Koenig, Felner, JAIR 39, 2010): the classic any-angle grid planner.

A compact reference for ``compare.py``, on this project's own line of sight. Vertices are cell
centres, 8-connected (a diagonal step needs both orthogonal neighbours free, as in the Moving AI
benchmarks). When a node is expanded, each neighbour is first tried with the node's parent as its
parent ("path 2", if the parent sees it), otherwise with the node itself ("path 1"). The eight
line-of-sight checks of one expansion go to the Taichi kernel as one batch.
"""

import heapq
import math

import numpy as np

from mnhs_taichi.sight import TaichiSight

SQRT2 = math.sqrt(2.0)
MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
         (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2)]


def theta_star(sight: TaichiSight, start: tuple[int, int], goal: tuple[int, int]) -> tuple[np.ndarray, int]:
    """Path (K, 2) of cell-centre points px from ``start`` to ``goal`` cells (x, y), and expansions."""
    free = sight.free
    height, width = free.shape
    centre = {}

    def point(cell):
        p = centre.get(cell)
        if p is None:
            p = centre[cell] = (cell[0] + 0.5, cell[1] + 0.5)
        return p

    g = {start: 0.0}
    parent = {start: start}
    closed = set()
    gx, gy = point(goal)
    heap = [(math.hypot(gx - start[0] - 0.5, gy - start[1] - 0.5), start)]
    expanded = 0
    while heap:
        _, cell = heapq.heappop(heap)
        if cell in closed:
            continue
        if cell == goal:
            path = [goal]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return np.asarray([point(c) for c in path[::-1]]), expanded
        closed.add(cell)
        expanded += 1
        x, y = cell
        steps = []
        for dx, dy, cost in MOVES:
            nx, ny = x + dx, y + dy
            if not (0 <= nx < width and 0 <= ny < height) or not free[ny, nx] or (nx, ny) in closed:
                continue
            if dx and dy and not (free[y, nx] and free[ny, x]):
                continue
            steps.append(((nx, ny), cost))
        if not steps:
            continue
        grand = parent[cell]
        origin = np.repeat(np.asarray([point(grand)]), len(steps), axis=0)
        ends = np.asarray([point(c) for c, _ in steps])
        sees = sight.segments(origin, ends) if grand != cell else np.zeros(len(steps), bool)
        for (nb, cost), through_parent in zip(steps, sees):
            if through_parent:
                via, g_new = grand, g[grand] + math.dist(point(grand), point(nb))
            else:
                via, g_new = cell, g[cell] + cost
            if g_new < g.get(nb, math.inf):
                g[nb] = g_new
                parent[nb] = via
                px, py = point(nb)
                heapq.heappush(heap, (g_new + math.hypot(gx - px, gy - py), nb))
    return np.zeros((0, 2)), expanded
