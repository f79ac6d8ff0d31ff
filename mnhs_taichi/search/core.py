"""The MNHS search core (section III) shared by the graph and grid front ends of ``mnhs.py``.

The open list is one Python list kept sorted with ``bisect``, best entry last, so the band minima are
found by bisection. Per-node state lives in flat arrays (lists of floats/ints shared by reference,
a ``bytearray``), never in per-node objects.
"""

import heapq
import math
from bisect import bisect_left, bisect_right, insort
from collections.abc import Callable, Iterable
from dataclasses import dataclass

_NEW, _OPEN, _CLOSED = 0, 1, 2


class SearchInterrupted(Exception):
    """Raised out of a search whose ``interrupt`` callback returned True."""


@dataclass
class Found:
    path: list
    cost: float
    expanded: int
    order: list
    trace: list | None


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


def _finished(found: bool, source: int, target: int, g: list, parent: list, expanded: int, order: list,
              trace) -> Found:
    """The search's result: the path back from ``target`` through ``parent`` when ``found``."""
    if not found:
        return Found([], math.inf, expanded, order, trace)
    path = [target]
    while path[-1] != source:
        path.append(parent[path[-1]])
    return Found(path[::-1], g[target], expanded, order, trace)


def _search(source: int, target: int, size: int, expand: Callable[[int], Iterable[tuple[int, float]]],
            heuristic: Callable[[int], float], alpha: int, stop: str, record: bool,
            interrupt: Callable[[], bool] | None = None) -> Found:
    """The search core over nodes 0..size-1. Entries are ``(-f, g, -seq, node)``: best last.

    ``interrupt`` is polled every 1024 steps; when it returns True, :class:`SearchInterrupted`."""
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
        if interrupt is not None and not step & 1023 and interrupt():
            raise SearchInterrupted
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
    return _finished(found, source, target, g, parent, expanded, order, trace)


def _search_grid_one(cells: bytes, source: int, target: int, straight: tuple, diagonal: tuple,
                     heuristic: Callable[[int], float], record: bool,
                     interrupt: Callable[[], bool] | None = None, knight: tuple = ()) -> Found:
    """:func:`_search` with one neuron (A*) specialised for a padded grid ``cells`` (1 = free): a
    binary heap with lazy deletion instead of the sorted list, the moves inlined. Entries are
    ``(f, -g, seq, node)``, the same order as :func:`_search`'s, so it expands the same nodes in the
    same order and returns the same path. ``straight``: offsets; ``diagonal``: (offset, x-side
    offset, y-side offset), a diagonal move needing both sides free; ``knight``: the same for the
    moves (2, 1) and (1, 2), the sides being the two cells the move's segment crosses."""
    push, pop = heapq.heappush, heapq.heappop
    moves = ([(offset, 0, 0, 1.0) for offset in straight] + [(o, x, y, math.sqrt(2.0)) for o, x, y in diagonal]
             + [(o, x, y, math.sqrt(5.0)) for o, x, y in knight])
    size = len(cells)
    g = [math.inf] * size
    parent = [-1] * size
    closed = bytearray(size)
    g[source] = 0.0
    frontier = [(heuristic(source), -0.0, 0, source)]
    order = [source]
    trace = [] if record else None
    seq = 1
    expanded = 0
    found = False
    while frontier:
        _, minus_g, _, node = pop(frontier)
        g_node = -minus_g
        if g_node != g[node] or closed[node]:
            continue   # stale: the node was reached again with a better g, or already expanded
        if node == target:
            found = True
            break
        if interrupt is not None and not expanded & 1023 and interrupt():
            raise SearchInterrupted
        closed[node] = 1
        if record:
            trace.append((expanded, 0, node))
        expanded += 1
        for offset, side_x, side_y, cost in moves:
            nb = node + offset
            if cells[nb] and (not side_x or (cells[node + side_x] and cells[node + side_y])):
                g_new = g_node + cost
                if g_new < g[nb]:
                    if g[nb] == math.inf:
                        order.append(nb)
                    g[nb] = g_new
                    parent[nb] = node
                    closed[nb] = 0
                    push(frontier, (g_new + heuristic(nb), -g_new, seq, nb))
                    seq += 1
    return _finished(found, source, target, g, parent, expanded, order, trace)
