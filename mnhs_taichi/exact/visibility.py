"""A map prepared for many exact queries: its sparse visibility graph, built once, then each query
one compiled A* (``kernels/visibility.py``), as Polyanya builds its navigation mesh once per map.

The graph has the convex corners of the map and every pair of them that sees each other with the
line tangent at both ends (Oh and Leong's sparse visibility graph). A query joins its start and goal
to the corners they see, tangent at the corner (two launches), and searches once: A* under the
straight-line heuristic, the path kept taut at every corner (the rule of ``corners.py``'s lazy
expansion). The two searches prune by the same rules, so they find the same optimum; the lazy one
needs no preparation, which is why a single query (the app's) uses it.

Building costs one sight walk per candidate pair: from a hundredth of a second on a small game map
to tens of seconds on a 512 x 512 map with 10 % random obstacles (``docs/results.md``); the graph
is kept with the map's ``CornerGraph`` (the last two grids).
"""

import math
import time

import numpy as np

from mnhs_taichi.maps.grid import inflate


class VisibilityGraph:
    """The sparse visibility graph of a :class:`~mnhs_taichi.exact.corners.CornerGraph`: ``edges``
    pairs of corners, built in ``seconds``. ``progress(done, total)`` is told after each launch of
    the build; ``should_stop()`` is polled between them (``SearchInterrupted``)."""

    def __init__(self, graph, progress=None, should_stop=None):
        import cv2

        from kernels import tiles
        from kernels import visibility as kernel
        from mnhs_taichi.search.core import SearchInterrupted

        t0 = time.perf_counter()
        self.kernel, self.graph = kernel, graph
        order, self.tiles = tiles.tiles(graph.corners, graph.quadrant)
        self.nodes = np.ascontiguousarray(np.concatenate([graph.corners[order], graph.quadrant[order]], axis=1))
        n = len(self.nodes)
        sources = np.column_stack([self.nodes, np.arange(1, n + 1)])
        found = []
        for first in range(0, n, kernel.CHUNK):
            if should_stop is not None and should_stop():
                raise SearchInterrupted
            chunk = kernel.pairs(graph.grid, graph.clearance, self.nodes, self.tiles, sources[first:first + kernel.CHUNK])
            chunk[:, 0] += first
            found.append(chunk)
            if progress is not None:
                progress(min(first + kernel.CHUNK, n), n)
        pairs = np.concatenate(found) if found else np.zeros((0, 2), dtype=np.int32)
        self.edges = len(pairs)
        tail, head = np.concatenate([pairs[:, 0], pairs[:, 1]]), np.concatenate([pairs[:, 1], pairs[:, 0]])
        by_tail = np.lexsort((head, tail))
        self.targets = np.ascontiguousarray(head[by_tail], dtype=np.int32)
        self.offsets = np.concatenate([[0], np.cumsum(np.bincount(tail, minlength=n))]).astype(np.int32)
        # Each query's arrays, reused: the corners, then the start and the goal.
        self.xy = np.zeros((n + 2, 4), dtype=np.int64)
        self.xy[:n] = self.nodes
        self.to_goal = np.zeros(n, dtype=np.uint8)
        self.g, self.key = np.empty(n + 2), np.empty(n + 2)
        self.parent, self.heap, self.where = (np.empty(n + 2, dtype=np.int32) for _ in range(3))
        # The free cells' regions (4-connected, as ``grid.connected`` has them): reachability per query
        # without a flood fill.
        self.regions = cv2.connectedComponents(graph.grid[1:-1, 1:-1], connectivity=4)[1]
        self.seconds = time.perf_counter() - t0

    def connected(self, a, b) -> bool:
        """Can a point robot get from cell ``a`` to cell ``b`` (x, y) at all (``grid.connected``)?"""
        (ax, ay), (bx, by) = a, b
        grid = self.graph.grid
        return bool(grid[ay + 1, ax + 1] and grid[by + 1, bx + 1] and self.regions[ay, ax] == self.regions[by, bx])

    def shortest_path(self, source, target):
        """The exact shortest path between the points ``source`` and ``target`` (x, y) px: ``(vertices
        (K, 2) int64 doubled, length px, expanded)``, as ``corners.shortest_path`` answers."""
        graph, kernel, n = self.graph, self.kernel, len(self.nodes)
        ends = graph.doubled([source, target])
        points = np.column_stack([ends, np.zeros((2, 3), dtype=np.int64)])
        seen = kernel.pairs(graph.grid, graph.clearance, self.nodes, self.tiles, points)
        self.xy[n:, :2] = ends
        self.to_goal.fill(0)
        self.to_goal[seen[seen[:, 0] == 1, 1]] = 1
        starts = np.ascontiguousarray(seen[seen[:, 0] == 0, 1])
        found, expanded = kernel.search(graph.grid, graph.clearance, self.xy, self.offsets, self.targets, starts, self.to_goal, self.g, self.parent,
                                        self.key, self.heap, self.where)
        if not found:
            return np.zeros((0, 2), dtype=np.int64), math.inf, expanded
        path = [n + 1]
        while path[-1] != n:
            path.append(int(self.parent[path[-1]]))
        return self.xy[path[::-1], :2].copy(), float(self.g[n + 1]), expanded


def prepare(m, radius: float = 0.0, progress=None, should_stop=None) -> VisibilityGraph:
    """Prepare the map ``m`` (a :class:`~mnhs_taichi.GridMap` or a bool free grid) for exact queries
    with robot ``radius`` px: its sparse visibility graph is built (or found, when it was already)
    and kept, and ``planner="exact"`` on that map and radius then searches it instead of expanding
    corners lazily. Worth it for many queries on one map (a benchmark, a study, a fleet)."""
    from mnhs_taichi.exact.corners import corner_graph, require_int64

    free = np.asarray(getattr(m, "free", m), dtype=bool)
    graph = corner_graph(inflate(free, radius) if radius > 0 else free)
    if graph.visibility is None:
        require_int64()
        graph.visibility = VisibilityGraph(graph, progress, should_stop)
    return graph.visibility
