"""Independent references the tests compare the searches with: textbook Dijkstra on a dense graph
and on the grid's cell moves, and the exact sight rule in rationals (heapq, fractions, no code of
the package)."""

import heapq
import math
from fractions import Fraction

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


def random_graphs(rng, count: int, n: int, blocked: float, directed: bool = False, stretch: float = 1.0):
    """``count`` dense graphs on ``n`` random points of a 100 x 100 square, ``(weights (count, n, n),
    points (count, n, 2))``: an edge weighs its Euclidean length, a third of them times a factor up to
    ``stretch`` (never less: the Euclidean heuristic stays admissible), a fraction ``blocked`` cut
    (inf); symmetric unless ``directed``."""
    points = rng.uniform(0, 100, (count, n, 2))
    weights = np.hypot(*(points[:, :, None] - points[:, None]).transpose(3, 0, 1, 2))
    weights = weights * np.where(rng.random((count, n, n)) < 1 / 3, rng.uniform(1, stretch, (count, n, n)), 1.0)
    cut = rng.random((count, n, n)) < blocked
    if not directed:
        weights, cut = np.minimum(weights, weights.transpose(0, 2, 1)), cut | cut.transpose(0, 2, 1)
    weights[cut] = np.inf
    weights[:, np.arange(n), np.arange(n)] = 0.0
    return weights, points


def axis_interval(a, d, lo, hi):
    """Liang-Barsky on one axis: the t range ``(t_lo, t_hi)`` where ``a + t d`` lies in [lo, hi],
    empty when t_lo > t_hi. Elementwise on numpy arrays (floats) and on Python numbers (Fractions:
    exact), the one box test of the float eps band (band.py) and the rational sight reference
    (test_exact.py)."""
    flat = d == 0
    safe = np.where(flat, 1, d)
    t1, t2 = (lo - a) / safe, (hi - a) / safe
    inside = (lo <= a) & (hi >= a)
    t_lo = np.where(flat, np.where(inside, -math.inf, math.inf), np.minimum(t1, t2))
    t_hi = np.where(flat, np.where(inside, math.inf, -math.inf), np.maximum(t1, t2))
    return t_lo, t_hi


def reference_free(free: np.ndarray, a, b) -> bool:
    """The exact rule by brute force in rationals: the segment a-b (x, y) enters no open obstacle
    square (the outside included), runs along no edge between two obstacle cells and passes no
    point where two obstacle cells touch diagonally."""
    height, width = free.shape
    blocked = np.pad(~free, 1, constant_values=True)   # blocked[r + 1, c + 1] is cell (r, c)
    (ax, ay), (bx, by) = (Fraction(v) for v in a), (Fraction(v) for v in b)
    dx, dy = bx - ax, by - ay

    def at(t):
        return ax + t * dx, ay + t * dy

    for r, c in zip(*np.nonzero(blocked)):
        x0, y0 = c - 1, r - 1
        ix, iy = (tuple(t.item() for t in axis_interval(p, d, lo, lo + 1)) for p, d, lo in ((ax, dx, x0), (ay, dy, y0)))
        t0, t1 = max(ix[0], iy[0], 0), min(ix[1], iy[1], 1)
        if t1 > t0:
            x, y = at((t0 + t1) / 2)
            if x0 < x < x0 + 1 and y0 < y < y0 + 1:
                return False
            # Along an edge of this square: is the square on the other side blocked too?
            if x in (x0, x0 + 1) and dx == 0 and blocked[r, c + (1 if x == x0 + 1 else -1)]:
                return False
            if y in (y0, y0 + 1) and dy == 0 and blocked[r + (1 if y == y0 + 1 else -1), c]:
                return False
    for j in range(height + 1):
        for i in range(width + 1):
            ul, ur = blocked[j, i], blocked[j, i + 1]
            dl, dr = blocked[j + 1, i], blocked[j + 1, i + 1]
            if not ((ul and dr) or (ur and dl)):
                continue
            cross = (i - ax) * dy - (j - ay) * dx
            if cross == 0 and min(ax, bx) <= i <= max(ax, bx) and min(ay, by) <= j <= max(ay, by):
                return False
    return True
