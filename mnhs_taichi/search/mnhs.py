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

The search core is ``core.py``.
"""

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mnhs_taichi.search import compiled
from mnhs_taichi.search.core import SearchInterrupted, Found, _search, _search_grid_one  # noqa: F401  (SearchInterrupted: API)

STOPS = ("optimal", "first")
HEURISTICS = ("euclidean", "squared")
SQRT2 = math.sqrt(2.0)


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


def _check(alpha: int, stop: str) -> None:
    if not (isinstance(alpha, (int, np.integer)) and alpha >= 1):
        raise ValueError(f"alpha (neurons) must be an integer >= 1, got {alpha!r}")
    if stop not in STOPS:
        raise ValueError(f"stop must be one of {STOPS}, got {stop!r}")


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


def _result(found: Found, path: np.ndarray, order: np.ndarray, trace) -> SearchResult:
    status = SearchStatus.FOUND if found.path else SearchStatus.NO_PATH
    return SearchResult(status=status, path=path, cost=float(found.cost), expanded=found.expanded,
                        order=order, trace=trace)


CORES = ("auto", "compiled", "python", "general")   # the search seam of mnhs_grid


def mnhs_grid(free: np.ndarray, start, goal, alpha: int = 2, connectivity: int = 8,
              heuristic: str = "euclidean", stop: str = "optimal", record: bool = False,
              interrupt: Callable[[], bool] | None = None, core: str = "auto") -> SearchResult:
    """MNHS on the occupancy grid ``free`` (H, W) bool from cell ``start`` to ``goal`` (x, y).

    Moves cost 1 (straight) and sqrt(2) (diagonal, only when both orthogonal neighbours are free).
    ``connectivity=16`` adds the moves (2, 1) and (1, 2), cost sqrt(5), each needing the two cells
    its segment crosses free (one neuron only: the coarse seed search, whose lengths it brings
    within 2.7 % of Euclidean instead of 8.2 %).
    ``heuristic="euclidean"`` is admissible; ``"squared"`` (the paper's maze example) is not.
    ``.path`` and ``.order`` are (K, 2) int cells (x, y); the cost is in cells. ``interrupt``: polled
    every 1024 steps, :class:`SearchInterrupted` when it returns True.

    ``core`` is the search seam. ``"compiled"`` runs a Taichi kernel (``compiled.py``): with one
    neuron (A*) the binary heap of ``kernels/gridsearch.py``, with more the block list of
    ``kernels/bands.py``. ``"python"`` runs the specialised A* loop of ``core.py`` (with more
    neurons, the general core), ``"general"`` the general multi-neuron core: all expand the same
    nodes in the same order. ``"auto"`` picks the kernel when Taichi runs (or will start) on the
    CPU, where a serial kernel is native code, and the Python loop on a GPU backend, where it would
    be one GPU thread (and Vulkan devices may lack its float64); ``"compiled"`` on a GPU backend
    says so in one warning and runs the Python loop.
    """
    _check(alpha, stop)
    if core not in CORES:
        raise ValueError(f"core must be one of {', '.join(CORES)}, got {core!r}")
    specialised = alpha == 1 and core != "general"
    if connectivity not in (4, 8, 16):
        raise ValueError(f"connectivity must be 4, 8 or 16, got {connectivity!r}")
    if connectivity == 16 and not specialised:
        raise ValueError("connectivity 16 is for one neuron (alpha = 1) only")
    if heuristic not in HEURISTICS:
        raise ValueError(f"heuristic must be one of {HEURISTICS}, got {heuristic!r}")
    free = np.asarray(free, dtype=bool)
    height, width = free.shape
    for role, (x, y) in (("start", start), ("goal", goal)):
        if not (0 <= x < width and 0 <= y < height) or not free[y, x]:
            raise ValueError(f"{role} ({x},{y}) is not a free cell of the {width}x{height} grid")
    pad = 2 if connectivity == 16 else 1   # a border of blocked cells as deep as the longest move
    stride = width + 2 * pad
    padded = np.pad(free, pad, constant_values=False).astype(np.uint8).ravel()
    straight = (1, -1, stride, -stride)
    diagonal = tuple((dy * stride + dx, dx, dy * stride) for dx in (1, -1) for dy in (1, -1))
    if connectivity == 4:
        diagonal = ()
    # (2, 1) crosses the cells (1, 0) and (1, 1) on its way; (1, 2) the cells (0, 1) and (1, 1).
    knight = ()
    if connectivity == 16:
        knight = tuple(move for sx in (1, -1) for sy in (1, -1) for move in (
            (sy * stride + 2 * sx, sx, sy * stride + sx),          # (2, 1): cells (1, 0) and (1, 1)
            (2 * sy * stride + sx, sy * stride, sy * stride + sx)))  # (1, 2): cells (0, 1) and (1, 1)

    def expand(node: int) -> list[tuple[int, float]]:
        moves = [(node + o, 1.0) for o in straight if cells[node + o]]
        for o, ox, oy in diagonal:
            if cells[node + o] and cells[node + ox] and cells[node + oy]:
                moves.append((node + o, SQRT2))
        return moves

    goal_x, goal_y = goal[0] + pad, goal[1] + pad
    if heuristic == "euclidean":
        def h(node: int) -> float:
            return math.hypot(node % stride - goal_x, node // stride - goal_y)
    else:
        def h(node: int) -> float:
            dx, dy = node % stride - goal_x, node // stride - goal_y
            return float(dx * dx + dy * dy)

    source = (start[1] + pad) * stride + start[0] + pad
    target = goal_y * stride + goal_x
    kernel = core in ("compiled", "auto") and compiled.available(warn=core == "compiled")
    cells = None if kernel else bytes(padded)
    moves = ([(o, 0, 0, 1.0) for o in straight] + [(o, x, y, SQRT2) for o, x, y in diagonal]
             + [(o, x, y, math.sqrt(5.0)) for o, x, y in knight])
    squared = heuristic == "squared"
    if kernel and alpha == 1:
        found = compiled.grid_astar(padded, source, target, moves, stride, (goal_x, goal_y), squared, h,
                                    record, interrupt)
    elif kernel:
        found = compiled.grid_mnhs(padded, source, target, moves, stride, (goal_x, goal_y), squared, h, alpha,
                                   stop, record, interrupt)
    elif specialised:   # A*: the specialised loop, the same expansions in the same order
        found = _search_grid_one(cells, source, target, straight, diagonal, h, record, interrupt, knight)
    else:
        found = _search(source, target, len(cells), expand, h, alpha, stop, record, interrupt)

    def to_cells(nodes) -> np.ndarray:
        nodes = np.asarray(nodes, dtype=np.int64)
        return np.stack([nodes % stride - pad, nodes // stride - pad], axis=1).reshape(-1, 2)

    trace = None
    if found.trace is not None:
        rows = np.asarray(found.trace, dtype=np.int64).reshape(-1, 3)
        trace = np.concatenate([rows[:, :2], to_cells(rows[:, 2])], axis=1)
    return _result(found, to_cells(found.path), to_cells(found.order), trace)
