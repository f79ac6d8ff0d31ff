"""The exact planner's search: Polyanya (Cui, Harabor and Grastien, IJCAI 2017) on the map's runs.

Polyanya searches a navigation mesh of convex polygons; here the mesh is the runs of ``funnel.py``
(each a maximal stretch of free cells in one row: a rectangle) and their portals (where two runs of
neighbouring rows share columns; runs that only touch at a corner share none, which is the corner
rule). A search node is a *root*, the start or a convex corner the path bends at, with the length
g of the path to it, and an *interval* of a portal that the root sees. Expanding it projects the
interval through the run beyond onto that run's far portals:

- what lies inside the cone from the root through the interval is seen from the same root
  (observable successors, the same g);
- what lies beside it is reached round an end of the interval, where that end is a portal's end
  (a lattice point with an obstacle beside it): that end becomes the root (non-observable
  successors, g grows by the way to it), and from it the path may also walk on along the entry line
  to the portals past the entry portal, into the row on the other side (a *walk*: a path that hugs
  an obstacle's straight side; a root on its interval's line sees nothing beyond it, so the walk
  takes the nearer end of each such portal as the next root);
- the run that holds the goal gives the goal itself, straight or round an end.

The heuristic is the length of the shortest way from the root through the interval to the goal
(the goal mirrored in the portal's line when it lies on the root's side): admissible, so the first
goal taken from the queue is the optimum. A root keeps the least g it has been reached with; nodes
of a root since reached shorter are dropped (Polyanya's root-level pruning: a tie is dropped too,
since either path's continuations are as short). Every step of the path lies in one run or walks a
run's side, so the path keeps the exact rule's closure; ``shortest_path`` still has it walked.

The search is one serial kernel (``kernels/intervals.py``), native code on the CPU backend, in slices
of ``SLICE`` expansions so that an interrupt is answered between them. The corner search
(``corners.CornerSearch``) is its reference in the tests, the same length to 1e-9 on every case.
"""

import math
import weakref

import numpy as np

from mnhs_taichi.exact.funnel import overlaps
from mnhs_taichi.search.compiled import in_slices
from mnhs_taichi.search.core import SearchInterrupted

SLICE = 1 << 17          # expansions between two polls for an interrupt
FIRST_CAPACITY = 1 << 15  # nodes the pool holds at first (doubled when a slice finds it full)

_MESHES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


class Mesh:
    """The runs of a ``corners.CornerGraph`` as the kernel reads them: ``runs`` (R, 3) int32 (top
    line, low x, high x, doubled), ``portals`` (2M, 3) int32 (the run beyond, low x, high x: every
    run's portals to the row below, then to the row above), ``offsets`` (R + 1, 2) int32 (where each
    run's portals below and above begin), ``stride`` (lattice points a row), ``reserve`` (the most
    nodes one expansion makes)."""

    def __init__(self, graph):
        label, row, first, end = graph.runs
        self.label = label
        width = graph.grid.shape[1]
        above, below = overlaps(row, first, end, width)   # below lies in the row under above
        low = 2 * np.maximum(first[above], first[below])
        high = 2 * np.minimum(end[above], end[below])
        up = np.lexsort((low, below))                      # each run's portals above, in x order
        downward = np.stack([below, low, high], axis=1)
        upward = np.stack([above[up], low[up], high[up]], axis=1)
        self.portals = np.ascontiguousarray(np.concatenate([downward, upward]), dtype=np.int32)
        n = len(row)
        count_down = np.bincount(above, minlength=n)
        count_up = np.bincount(below, minlength=n)
        self.offsets = np.zeros((n + 1, 2), dtype=np.int32)
        self.offsets[1:, 0] = np.cumsum(count_down)
        self.offsets[1:, 1] = len(above) + np.cumsum(count_up)
        self.offsets[0, 1] = len(above)
        self.runs = np.ascontiguousarray(np.stack([2 * row, 2 * first, 2 * end], axis=1), dtype=np.int32)
        self.stride = width + 1
        self.points = (graph.grid.shape[0] + 1) * self.stride
        most = int(max(count_down.max(initial=0), count_up.max(initial=0)))
        self.reserve = 5 * most + 8


def mesh(graph) -> Mesh:
    """``graph``'s mesh, built once."""
    found = _MESHES.get(graph)
    if found is None:
        found = _MESHES[graph] = Mesh(graph)
    return found


def interval_search(graph, source: np.ndarray, target: np.ndarray, bound: float = math.inf, should_stop=None):
    """The shortest path between the doubled cell centres ``source`` and ``target`` on ``graph``
    (a ``corners.CornerGraph``), shorter than ``bound`` px: ``(vertices (K, 2) int64 doubled, length
    px, expanded)``, vertices empty and length inf when there is none. ``should_stop()`` is polled
    between slices (``SearchInterrupted``)."""
    from kernels import intervals as kernel
    from mnhs_taichi.exact.bounds import polyline_length

    m = mesh(graph)
    (sx, sy), (tx, ty) = (tuple(int(v) for v in p) for p in (source, target))
    start, goal = int(m.label[sy // 2, sx // 2]), int(m.label[ty // 2, tx // 2])
    none = np.zeros((0, 2), dtype=np.int64), math.inf, 0
    if start < 0 or goal < 0:
        return none
    if start == goal:   # one rectangle: in sight
        vertices = np.array([[sx, sy], [tx, ty]], dtype=np.int64)
        length = polyline_length(vertices)
        return (vertices, length, 0) if length < bound else none
    capacity = max(FIRST_CAPACITY, 4 * m.reserve)
    ints = np.zeros((capacity, 8), dtype=np.int32)
    reals = np.zeros((capacity, 3), dtype=np.float64)
    heap_f, heap_i = np.zeros(capacity, dtype=np.float64), np.zeros(capacity, dtype=np.int32)
    best = np.full(m.points, math.inf)
    doubled_bound = 2.0 * bound if math.isfinite(bound) else math.inf
    # The start: its expansion queues every portal of its run.
    ints[0] = (sx, sy, int(m.runs[start, 0]), 1, start, kernel.START, -1, 0)
    state = np.array([1, 1, 0, kernel.RUNNING, -1], dtype=np.int32)   # the heap holds node 0, f = 0
    if should_stop is not None and should_stop():
        raise SearchInterrupted

    def step() -> int:
        return kernel.search_slice(m.offsets, m.portals, best, ints, reals, heap_f, heap_i, state, goal,
                                   (tx, ty), m.stride, doubled_bound, SLICE, m.reserve)

    def grow() -> None:
        nonlocal ints, reals, heap_f, heap_i
        ints, reals, heap_f, heap_i = (np.concatenate([part, np.zeros_like(part)])
                                       for part in (ints, reals, heap_f, heap_i))

    status = in_slices(kernel, step, grow, should_stop)
    expanded = int(state[kernel.EXPANDED])
    if status != kernel.FOUND:
        return none[0], math.inf, expanded
    vertices = [(tx, ty)]
    node = int(state[kernel.FINAL])
    while node >= 0:
        root = (int(ints[node, kernel.RX]), int(ints[node, kernel.RY]))
        if root != vertices[-1]:
            vertices.append(root)
        node = int(ints[node, kernel.PARENT])
    vertices = np.array(vertices[::-1], dtype=np.int64)
    return vertices, polyline_length(vertices), expanded

