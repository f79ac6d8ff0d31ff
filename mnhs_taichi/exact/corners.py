"""``planner="exact"``: the exact any-angle optimum, the paper's beta -> infinity end.

A shortest path among the obstacle squares bends only at convex obstacle corners: lattice points
with exactly one of their four cells blocked (SPEC, "Engine"): the optimum is a shortest path on
the visibility graph of those corners, the start and the goal. Three searches find it
(``shortest_path``). Where the map has no holes, the grid route (``bounds.grid_route``: a path
pulled tight through the rows of free cells, ``funnel.py``) is the optimum once it is taut. Between
cell centres on the CPU backend, Polyanya's interval search on those rows answers
(``intervals.py``). Else the corner search (``CornerSearch``) runs, bounded by the grid route's
length: the graph is never built; expanding a node is one launch of ``kernels/corners.py`` over
every node at once, which keeps an edge only when it is useful (it improves the far node's g and
keeps g + h under the goal's), tangent at the far corner and taut at the near one (Oh & Leong's
taut-path pruning), and in sight by the exact integer rule, the cheap tests first.

The optimum touches the corners it bends at. The path reported moves each of its corners, and every
corner its segments touch on the way, ``CORNER_OFFSET`` px diagonally away from the corner's
obstacle cell; that path then passes the strict float64 rule (touching blocked) of ``geometry``
and is at most ``2 CORNER_OFFSET`` px per corner longer than the optimum.
"""

import functools
import heapq
import math

import numpy as np

from mnhs_taichi.maps.grid import cell_centre, clearance, convex_corners, without_holes
from mnhs_taichi.maps.memo import per_grid
from mnhs_taichi.engine.oneshot import SearchPlanner
from mnhs_taichi.search.core import SearchInterrupted
from mnhs_taichi.runtime import ensure_started, on_cpu
from mnhs_taichi.exact import funnel
from mnhs_taichi.exact.bounds import grid_bound, grid_route
from mnhs_taichi.exact.intervals import interval_search
from mnhs_taichi.exact.taut import is_taut

CORNER_OFFSET = 1e-7   # px; the nearest a segment between lattice points passes a corner it misses is
                       # about 0.25 / map size px (2.5e-4 on 1000 px), far beyond this
GREEDY_WEIGHT = 2.0    # the first run's heuristic weight: a bound fast, not the optimum
BATCH = 32             # nodes expanded per kernel launch
GREEDY_LIMIT = 3000    # expansions the greedy run may take
HIT_CAPACITY = 1 << 20  # edges one launch may return (a batch with more is split)


class CornerGraph:
    """The convex corners of ``free`` (H, W) bool in the kernels' doubled coordinates.

    ``grid``: the map padded with one obstacle cell, uint8 (1 = free), and its ``clearance``;
    ``corners`` (N, 2) int64;
    ``quadrant`` (N, 2) int64: the direction (sx, sy) = (+-1, +-1) from each corner to its obstacle
    cell; ``lookup`` (H + 3, W + 3, 2): the same for every lattice point, (0, 0) where it is no
    convex corner; ``visibility``: the map's prepared ``visibility.VisibilityGraph``, or None.
    """

    def __init__(self, free: np.ndarray):
        self.visibility = None
        padded = np.pad(np.asarray(free, dtype=bool), 1, constant_values=False)
        self.grid = np.ascontiguousarray(padded, dtype=np.uint8)
        self.clearance = np.pad(clearance(free), 1)   # the padding is obstacle: 0
        # Lattice point (i, j) of the padded grid has cells (j-1, i-1), (j-1, i), (j, i-1), (j, i).
        self.lookup = convex_corners(padded)
        j, i = np.nonzero((self.lookup != 0).any(axis=-1))
        self.corners = np.stack([2 * i, 2 * j], axis=1).astype(np.int64)
        self.quadrant = self.lookup[j, i].astype(np.int64)

    @functools.cached_property
    def runs(self):
        """The free cells' rows of runs (``funnel.runs``), for the grid route's channel."""
        return funnel.runs(self.grid)

    @functools.cached_property
    def run_tree(self):
        """The runs' breadth-first forest (``funnel.run_tree``): on a map without holes, the one
        chain of runs between any two."""
        _, row, first, end = self.runs
        return funnel.run_tree(row, first, end, self.grid.shape[1])

    @functools.cached_property
    def simply_connected(self) -> bool:
        """Do the free cells enclose no obstacle (``grid.without_holes``)?"""
        return without_holes(self.grid)

    @staticmethod
    def doubled(point) -> np.ndarray:
        """A point (x, y) px (on the half-integer lattice) in doubled padded coordinates."""
        return np.rint((np.asarray(point, dtype=np.float64) + 1.0) * 2.0).astype(np.int64)

    @staticmethod
    def to_px(points: np.ndarray) -> np.ndarray:
        return np.asarray(points, dtype=np.float64) / 2.0 - 1.0

    def touched(self, vertices: np.ndarray) -> np.ndarray:
        """The polyline through doubled ``vertices`` (K, 2) with every convex corner strictly inside a
        segment put in, in order: the lattice points of a segment are its ends' gcd steps apart."""
        a, b = vertices[:-1], vertices[1:]
        d = b - a
        n = np.maximum(np.gcd(np.abs(d[:, 0]), np.abs(d[:, 1])), 1)
        seg = np.repeat(np.arange(len(a)), n)   # each segment's start, then its inner points
        k = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
        points = a[seg] + k[:, None] * (d[seg] // n[seg, None])
        inner = k > 0
        lattice = (points % 2 == 0).all(axis=1)
        quad = np.zeros_like(points)
        quad[lattice] = self.lookup[points[lattice, 1] // 2, points[lattice, 0] // 2]
        keep = ~inner | (quad != 0).any(axis=1)
        return np.concatenate([points[keep], vertices[-1:]])


def corner_graph(free: np.ndarray) -> CornerGraph:
    """The :class:`CornerGraph` of ``free``, kept for the next search on the same grid (``maps.memo``)."""
    return per_grid("corner graph", free, CornerGraph)


class CornerSearch:
    """Best-first runs on one corner graph between two points (the kernels' arrays, reused);
    ``beyond``: a length the runs will never look past (their bound), which spares the heuristic's
    counts there (``bounds.grid_bound``)."""

    def __init__(self, graph: CornerGraph, source, target, should_stop=None, batch: int = BATCH,
                 beyond: float = math.inf):
        from kernels import corners as kernel
        from kernels.tiles import tiles

        self.kernel, self.graph, self.should_stop, self.batch = kernel, graph, should_stop, batch
        points = np.concatenate([graph.corners, graph.doubled([source, target])])
        quadrant = np.concatenate([graph.quadrant, np.zeros((2, 2), dtype=np.int64)])
        order, self.tiles = tiles(points, quadrant)
        self.points = points[order]
        self.nodes = np.ascontiguousarray(np.concatenate([self.points, quadrant[order]], axis=1))
        where = np.argsort(order)
        self.start, self.goal = int(where[len(points) - 2]), int(where[len(points) - 1])
        n = len(points)
        self.state = np.zeros((n, 2))   # h, g
        straight = 0.5 * np.hypot(*(self.points - self.points[self.goal]).T.astype(np.float64))
        grid = grid_bound(kernel, graph.grid, self.points, self.points[self.goal], beyond)
        self.state[:, 0] = np.maximum(straight, grid)
        self.tile_h = np.minimum.reduceat(self.state[:, 0], self.tiles[:, 4])
        # Room for the hits of a whole batch; a batch that finds more is expanded again node by node
        # (one node sees at most n).
        capacity = max(n, min(batch * n, HIT_CAPACITY))
        self.hits = np.zeros((capacity + 1, 2), dtype=np.int64)
        self.steps = np.zeros(capacity)
        self.expanded = 0

    def run(self, weight: float = 1.0, bound: float = math.inf, limit: int | None = None):
        """Best-first search on f = g + weight h, keeping only nodes with g + h < ``bound``:
        ``(node ids, cost)``, ([], inf) when no path is under the bound or after ``limit`` expansions.
        ``weight = 1`` is A*, optimal.

        Each step expands the ``batch`` best open nodes in one launch (neurons of one step, as MNHS
        has them, but all from the front). A node whose g improves later is opened again, so the
        result is the same as one node a step; the goal ends the search only as the best node."""
        kernel, graph, points, state = self.kernel, self.graph, self.points, self.state
        h, g = state[:, 0], state[:, 1]
        g[:] = math.inf
        g[self.start] = 0.0
        parent = np.full(len(points), -1, dtype=np.int64)
        goal, target = self.goal, points[self.goal]
        open_list = [(weight * h[self.start], 0.0, 0, self.start)]
        seq = 1
        budget = math.inf if limit is None else self.expanded + limit
        while open_list and self.expanded < budget:
            if self.should_stop is not None and self.should_stop():
                raise SearchInterrupted
            batch = []
            while open_list and len(batch) < self.batch:
                entry = heapq.heappop(open_list)
                node = entry[3]
                if entry[1] != g[node]:
                    continue   # stale: the node was reached again with a better g
                if node == goal:
                    if not batch:
                        path = [goal]
                        while path[-1] != self.start:
                            path.append(int(parent[path[-1]]))
                        return path[::-1], float(g[goal])
                    heapq.heappush(open_list, entry)   # it waits until it is the best
                    break
                batch.append(node)
            if not batch:
                break
            self.expanded += len(batch)
            rows = np.asarray(batch, dtype=np.int64)
            arrival = np.where((parent[rows] >= 0)[:, None], points[rows] - points[np.maximum(parent[rows], 0)], 0)
            jobs = np.column_stack([rows, arrival])
            found = kernel.expand(graph.grid, graph.clearance, self.nodes, self.tiles, state, self.tile_h, jobs, self.hits,
                                  self.steps, target, min(bound, g[goal]))
            if found is None:   # too many hits for one launch: one node at a time, same order
                parts = [kernel.expand(graph.grid, graph.clearance, self.nodes, self.tiles, state, self.tile_h, jobs[j:j + 1],
                                       self.hits, self.steps, target, min(bound, g[goal])) for j in range(len(jobs))]
                found = tuple(np.concatenate([part[i] + (j if i == 0 else 0) for j, part in enumerate(parts)])
                              for i in range(3))
            k, seen, lengths = found
            for node, c, length in zip(rows[k].tolist(), seen.tolist(), lengths.tolist()):
                g_new = g[node] + length
                if g_new < g[c]:
                    g[c] = g_new
                    parent[c] = node
                    heapq.heappush(open_list, (g_new + weight * h[c], g_new, seq, c))
                    seq += 1
        return [], math.inf


def shortest_path(free: np.ndarray, source, target, should_stop=None, graph: CornerGraph | None = None,
                  under: float | None = None, corners: bool = False):
    """The exact shortest path between the points ``source`` and ``target`` (x, y) px, each a cell
    centre or a lattice point: ``(vertices (K, 2) int64 doubled, length px, expanded)``, vertices
    empty and length inf when there is none. ``should_stop`` is polled while it searches.

    Where the map has no holes, the grid route (``grid_route``) comes first: once taut it is the
    optimum (``taut.py``), and ``expanded`` is 0. Else, between cell centres on the CPU backend, the
    interval search answers (``intervals.py``: Polyanya on the runs, ``expanded`` its nodes). The
    corner search (A* on the convex corners, ``expanded`` its corners) answers the rest, bounded
    from above by the grid route where there is one; its heuristic is the larger of the straight
    line and a lower bound from the grid (``grid_bound``: a maze's corridors, not the crow's
    flight). Without a grid path (an end off the cell centres) a greedy run (f = g + 2 h, at most
    ``GREEDY_LIMIT`` expansions) gives the bound instead, or the optimal run goes unbounded.
    ``under``: the length of a path the caller has (the polish's own): only shorter ones are looked
    for, none found is the empty answer. ``corners``: the corner search only (a benchmark's)."""
    graph = graph if graph is not None else corner_graph(free)
    ends = graph.doubled([source, target])
    if np.array_equal(ends[0], ends[1]):
        return ends[:1], 0.0, 0   # already there
    ensure_started()
    if graph.visibility is not None and under is None:   # the map was prepared (``visibility.prepare``)
        return graph.visibility.shortest_path(source, target)
    route = None
    if under is None and graph.simply_connected and not corners:
        route = grid_route(graph, free, source, target, should_stop)
        if route is not None and is_taut(graph, route[0]):
            return route[0], route[1], 0   # no search
    if (ends % 2 == 1).all() and on_cpu() and not corners:
        return interval_search(graph, ends[0], ends[1], math.inf if under is None else under, should_stop)
    if under is None and route is None:
        route = grid_route(graph, free, source, target, should_stop)
    reach = under if under is not None else (route[1] if route is not None else math.inf)
    search = CornerSearch(graph, source, target, should_stop, beyond=reach * (1.0 + 1e-9) + 1e-6)
    if under is not None:
        path, cost = search.run(bound=under)
        return (search.points[path] if path else np.zeros((0, 2), dtype=np.int64)), cost, search.expanded
    path, cost = [], reach
    if math.isinf(cost):   # no bound from the grid: a greedy run's, if it finds a path soon
        path, cost = search.run(weight=GREEDY_WEIGHT, limit=GREEDY_LIMIT)
    better, best = search.run(bound=cost * (1.0 + 1e-12) + 1e-9 if math.isfinite(cost) else math.inf)
    if better:
        path, cost = better, best
    elif not path and math.isfinite(cost):   # nothing under the grid's bound (never expected): unbounded
        search = CornerSearch(graph, source, target, should_stop)
        path, cost = search.run()
    if not path:
        return np.zeros((0, 2), dtype=np.int64), math.inf, search.expanded
    return search.points[path], cost, search.expanded


def clear_of_corners(graph: CornerGraph, vertices: np.ndarray, offset: float = CORNER_OFFSET,
                     shift=(0, 0)) -> np.ndarray:
    """The path through doubled ``vertices`` in px, every corner it touches (bends included) moved
    ``offset`` px diagonally away from that corner's obstacle cell; ``shift`` (x, y) whole cells added
    first (a graph of a window of the map: the same floats as the whole map's)."""
    if len(vertices) == 0:
        return np.zeros((0, 2))
    points = graph.touched(np.asarray(vertices, dtype=np.int64))
    inside = (points % 2 == 0).all(axis=1)
    away = np.zeros((len(points), 2))
    away[inside] = graph.lookup[points[inside, 1] // 2, points[inside, 0] // 2]
    return graph.to_px(points + 2 * np.asarray(shift, dtype=np.int64)) - offset * away


def require_int64() -> None:
    """Raise ``BackendError`` before anything runs (instead of a crash inside Taichi) where the
    backend lacks the 64-bit integers the exact planner's kernels need."""
    from mnhs_taichi.runtime import BackendError, supports_int64

    if not supports_int64():
        raise BackendError(f"the exact planner's kernels need 64-bit integers, which {ensure_started()} lacks "
                           "(shaderInt64): run it with --arch cpu")


class ExactPlanner(SearchPlanner):
    """The exact any-angle optimum from cell ``start`` to ``goal`` on ``m`` (obstacles grown by
    ``config.radius``); ``run`` searches once. Construction checks the problem."""

    STAGE = "search"

    @functools.cached_property
    def graph(self) -> CornerGraph:
        return corner_graph(self.free)

    @property
    def reachable(self) -> bool:
        prepared = self.graph.visibility   # a prepared map knows its regions already
        return self.problem.reachable if prepared is None else prepared.connected(self.start, self.goal)

    def _search(self, should_stop):
        require_int64()
        vertices, _, expanded = shortest_path(self.free, cell_centre(self.start), cell_centre(self.goal),
                                              should_stop, self.graph)
        return clear_of_corners(self.graph, vertices), expanded, None
