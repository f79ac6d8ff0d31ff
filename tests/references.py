"""Independent references the tests compare the searches with: textbook Dijkstra on a dense graph
and on the grid's cell moves (heapq, no code of the package)."""

import heapq
import math

import numpy as np


def dijkstra(adj: np.ndarray, source: int) -> np.ndarray:
    n = len(adj)
    best = np.full(n, np.inf)
    best[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, i = heapq.heappop(heap)
        if d > best[i]:
            continue
        for j in range(n):
            w = adj[i, j]
            if j != i and np.isfinite(w) and d + w < best[j]:
                best[j] = d + w
                heapq.heappush(heap, (best[j], j))
    return best


def grid_dijkstra(free: np.ndarray, start, goal, moves, clear) -> float:
    """Independent reference: Dijkstra over the cell moves (dx, dy), each allowed when
    ``clear(x, y, dx, dy)``, costing its Euclidean length."""
    height, width = free.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == goal:
            return d
        if d > best[(x, y)]:
            continue
        for dx, dy in moves:
            nx, ny = x + dx, y + dy
            if 0 <= nx < width and 0 <= ny < height and free[ny, nx] and clear(x, y, dx, dy):
                nd = d + math.hypot(dx, dy)
                if nd < best.get((nx, ny), math.inf):
                    best[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


def octile_dijkstra(free: np.ndarray, start, goal) -> float:
    """Dijkstra on the 8-connected grid, no corner cutting."""
    moves = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
    return grid_dijkstra(free, start, goal, moves,
                         lambda x, y, dx, dy: not (dx and dy) or (free[y, x + dx] and free[y + dy, x]))
