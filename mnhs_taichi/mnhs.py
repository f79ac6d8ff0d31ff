"""Multi-Neuron Heuristic Search (Kala, Shukla, Tiwari, section III): a multi-band A*.

``alpha`` neurons work one after the other. Each step, the open list's priorities ``f = g + h`` span
``[fmin, fmax]``; that range is cut into ``alpha`` equal bands and neuron k takes the lowest-f node
of band k (an empty band is skipped), so neuron 1 always holds the global minimum. Each taken node
is expanded as in the paper's steps 8-17: a neighbour already open or closed with an equal or
better ``g`` is discarded, a better one is (re-)opened. ``alpha = 1`` is exactly A*.

Stopping: ``stop="optimal"`` (default) ends when neuron 1 takes the goal; with an admissible
heuristic the path is then optimal, since nodes are re-opened on every improvement. ``stop="first"``
ends as soon as any neuron takes the goal (the paper's step 6 read literally).

One search core, two front ends: :func:`mnhs_graph` on a dense adjacency matrix (an EA individual's
graph; costs in px) and :func:`mnhs_grid` on the occupancy grid (4- or 8-connected, a diagonal move
needs both orthogonal neighbours free as in the Moving AI benchmarks, costs 1 and sqrt(2) cells).

The open list is one Python list kept sorted with ``bisect``, best entry last, so the band minima are
found by bisection. Per-node state lives in flat arrays (lists of floats/ints shared by reference,
a ``bytearray``), never in per-node objects.
"""

import enum
import math
from bisect import bisect_left, bisect_right, insort
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

STOPS = ("optimal", "first")
HEURISTICS = ("euclidean", "squared")
SQRT2 = math.sqrt(2.0)

_NEW, _OPEN, _CLOSED = 0, 1, 2


class SearchStatus(enum.Enum):
    FOUND = "found"
    NO_PATH = "no path"


@dataclass(frozen=True)
class SearchResult:
    """What one search reports.

    ``path``: vertex ids (graph) or cells (K, 2) int (x, y) (grid), source first; empty if no path.
    ``cost``: path cost (px on a graph, cells on the grid), ``inf`` if no path.
    ``expanded``: nodes expanded. ``order``: nodes in the order they were first discovered (the
    numbering of the paper's figure 1(b)). ``trace`` (only with ``record=True``): one row per
    expansion, ``(step, neuron, node)``; on the grid ``(step, neuron, x, y)``.
    """

    status: SearchStatus
    path: np.ndarray
    cost: float
    expanded: int
    order: np.ndarray
    trace: np.ndarray | None = None

    @property
    def found(self) -> bool:
        return self.status is SearchStatus.FOUND


@dataclass
class _Search:
    path: list
    cost: float
    expanded: int
    order: list
    trace: list | None


def _check(alpha: int, stop: str) -> None:
    if not (isinstance(alpha, (int, np.integer)) and alpha >= 1):
        raise ValueError(f"alpha (neurons) must be an integer >= 1, got {alpha!r}")
    if stop not in STOPS:
        raise ValueError(f"stop must be one of {STOPS}, got {stop!r}")


def _take(frontier: list, alpha: int) -> list:
    """Indices of the entries the neurons take this step: neuron 1 first, then bands 2..alpha."""
    last = len(frontier) - 1
    if alpha == 1 or last == 0:
        return [last]
    fmin = -frontier[last][0]
    fmax = -frontier[0][0]
    if fmax <= fmin:
        return [last]
    width = (fmax - fmin) / alpha
    taken = [last]
    for k in range(1, alpha):
        lo = fmin + k * width
        index = bisect_right(frontier, -lo, key=_neg_f) - 1
        if index < 0 or index in taken:
            continue
        if k < alpha - 1 and -frontier[index][0] >= lo + width:
            continue
        taken.append(index)
    return taken


def _neg_f(entry: tuple) -> float:
    return entry[0]


def _search(source: int, target: int, size: int, expand: Callable[[int], Iterable[tuple[int, float]]],
            heuristic: Callable[[int], float], alpha: int, stop: str, record: bool) -> _Search:
    """The search core over nodes 0..size-1. Entries are ``(-f, g, -seq, node)``: best last."""
    # Locals, not module globals, in the hot loop (a global lookup per neighbour is measurable).
    NEW, OPEN, CLOSED = _NEW, _OPEN, _CLOSED
    push, find = insort, bisect_left
    g = [math.inf] * size
    parent = [-1] * size
    seq_of = [0] * size
    state = bytearray(size)
    g[source] = 0.0
    frontier = [(-heuristic(source), 0.0, 0, source)]
    state[source] = OPEN
    order = [source]
    trace = [] if record else None
    seq = 1
    expanded = 0
    step = 0
    found = False
    while frontier:
        if alpha == 1 or len(frontier) == 1:
            node = frontier.pop()[3]
            if node == target:
                found = True
                break
            state[node] = CLOSED
            taken = (node,)
        else:
            indices = _take(frontier, alpha)
            taken = [frontier[i][3] for i in indices]
            if taken[0] == target or (stop == "first" and target in taken):
                found = True
                break
            if target in taken:
                # Only neuron 1 may end an optimal search; the goal waits in the open list for it.
                indices.pop(taken.index(target))
                taken.remove(target)
            for i in sorted(indices, reverse=True):
                del frontier[i]
            for node in taken:
                state[node] = CLOSED
        for neuron, node in enumerate(taken):
            if state[node] != CLOSED:
                continue  # an earlier neuron of this step re-opened it with a better g
            expanded += 1
            if record:
                trace.append((step, neuron, node))
            g_node = g[node]
            for nb, cost in expand(node):
                g_new = g_node + cost
                g_old = g[nb]
                if g_new >= g_old:
                    continue
                nb_state = state[nb]
                if nb_state == OPEN:
                    old = (-(g_old + heuristic(nb)), g_old, -seq_of[nb], nb)
                    del frontier[find(frontier, old)]
                elif nb_state == NEW:
                    order.append(nb)
                g[nb] = g_new
                parent[nb] = node
                state[nb] = OPEN
                seq_of[nb] = seq
                push(frontier, (-(g_new + heuristic(nb)), g_new, -seq, nb))
                seq += 1
        step += 1
    if not found:
        return _Search([], math.inf, expanded, order, trace)
    path = [target]
    while path[-1] != source:
        path.append(parent[path[-1]])
    return _Search(path[::-1], g[target], expanded, order, trace)


def mnhs_graph(adj: np.ndarray, coords: np.ndarray, source: int, target: int, alpha: int = 2,
               stop: str = "optimal", record: bool = False) -> SearchResult:
    """MNHS on a dense graph: ``adj`` (N, N) edge lengths px, ``inf`` = no edge (may be directed).

    ``coords`` (N, 2) px give the Euclidean heuristic to ``target`` (admissible when edge lengths are
    at least the Euclidean distances, as in a visibility graph). ``.path`` holds vertex ids.
    """
    _check(alpha, stop)
    adj = np.asarray(adj, dtype=np.float64)
    n = adj.shape[0]
    if adj.shape != (n, n):
        raise ValueError(f"adj must be square, got {adj.shape}")
    if not (0 <= source < n and 0 <= target < n):
        raise ValueError(f"source {source} and target {target} must be vertices 0..{n - 1}")
    # Plain lists: for the EA's small graphs (N ~ 7) numpy calls would cost more than the search.
    points = np.asarray(coords, dtype=np.float64).tolist()
    goal = points[target]
    h = [math.dist(p, goal) for p in points]
    neighbours = _neighbour_lists(adj)
    found = _search(source, target, n, neighbours.__getitem__, h.__getitem__, alpha, stop, record)
    return _result(found, np.asarray(found.path, dtype=np.int64), np.asarray(found.order, dtype=np.int64),
                   None if found.trace is None else np.asarray(found.trace, dtype=np.int64).reshape(-1, 3))


def _neighbour_lists(adj: np.ndarray) -> list[list[tuple[int, float]]]:
    """(j, weight) lists of the finite off-diagonal entries of each row of ``adj`` (N, N)."""
    n = len(adj)
    if n <= 24:
        inf = math.inf
        return [[(j, w) for j, w in enumerate(row) if w < inf and j != i] for i, row in enumerate(adj.tolist())]
    # Large, mostly blocked graphs (beta grown on a maze): pay per edge, not per matrix entry.
    finite = np.isfinite(adj)
    np.fill_diagonal(finite, False)
    rows, cols = np.nonzero(finite)
    pairs = list(zip(cols.tolist(), adj[rows, cols].tolist()))
    bounds = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))]).tolist()
    return [pairs[bounds[i]:bounds[i + 1]] for i in range(n)]


def _result(found: _Search, path: np.ndarray, order: np.ndarray, trace) -> SearchResult:
    status = SearchStatus.FOUND if found.path else SearchStatus.NO_PATH
    return SearchResult(status=status, path=path, cost=float(found.cost), expanded=found.expanded,
                        order=order, trace=trace)


def mnhs_grid(free: np.ndarray, start, goal, alpha: int = 2, connectivity: int = 8,
              heuristic: str = "euclidean", stop: str = "optimal", record: bool = False) -> SearchResult:
    """MNHS on the occupancy grid ``free`` (H, W) bool from cell ``start`` to ``goal`` (x, y).

    Moves cost 1 (straight) and sqrt(2) (diagonal, only when both orthogonal neighbours are free).
    ``heuristic="euclidean"`` is admissible; ``"squared"`` (the paper's maze example) is not.
    ``.path`` and ``.order`` are (K, 2) int cells (x, y); the cost is in cells.
    """
    _check(alpha, stop)
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
    if heuristic not in HEURISTICS:
        raise ValueError(f"heuristic must be one of {HEURISTICS}, got {heuristic!r}")
    free = np.asarray(free, dtype=bool)
    height, width = free.shape
    for role, (x, y) in (("start", start), ("goal", goal)):
        if not (0 <= x < width and 0 <= y < height) or not free[y, x]:
            raise ValueError(f"{role} ({x},{y}) is not a free cell of the {width}x{height} grid")
    stride = width + 2
    cells = bytes(np.pad(free, 1, constant_values=False).astype(np.uint8).ravel())
    straight = (1, -1, stride, -stride)
    diagonal = tuple((dy * stride + dx, dx, dy * stride) for dx in (1, -1) for dy in (1, -1))
    if connectivity == 4:
        diagonal = ()

    def expand(node: int) -> list[tuple[int, float]]:
        moves = [(node + o, 1.0) for o in straight if cells[node + o]]
        for o, ox, oy in diagonal:
            if cells[node + o] and cells[node + ox] and cells[node + oy]:
                moves.append((node + o, SQRT2))
        return moves

    goal_x, goal_y = goal[0] + 1, goal[1] + 1
    if heuristic == "euclidean":
        def h(node: int) -> float:
            return math.hypot(node % stride - goal_x, node // stride - goal_y)
    else:
        def h(node: int) -> float:
            dx, dy = node % stride - goal_x, node // stride - goal_y
            return float(dx * dx + dy * dy)

    source = (start[1] + 1) * stride + start[0] + 1
    target = goal_y * stride + goal_x
    found = _search(source, target, len(cells), expand, h, alpha, stop, record)

    def to_cells(nodes) -> np.ndarray:
        nodes = np.asarray(nodes, dtype=np.int64)
        return np.stack([nodes % stride - 1, nodes // stride - 1], axis=1).reshape(-1, 2)

    trace = None
    if found.trace is not None:
        rows = np.asarray(found.trace, dtype=np.int64).reshape(-1, 3)
        trace = np.concatenate([rows[:, :2], to_cells(rows[:, 2])], axis=1)
    return _result(found, to_cells(found.path), to_cells(found.order), trace)
