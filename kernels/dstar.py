"""D* Lite (Koenig and Likhachev, 2002: the optimised version of their figure 4) on the 8-connected
grid as one serial Taichi kernel: the incremental search robots re-plan with, the simulator's anchor.

It searches from the goal back to the robot. Between two calls the robot moves (``km`` grows by the
heuristic between its cells) and cells change; each changed cell and its eight neighbours get their
``rhs`` recomputed, so every edge whose cost changed is seen (a diagonal move needs both orthogonal
cells free, and those are the changed cell's neighbours). Then the queue is worked until the robot's
cell is consistent and no key ahead of it is left. Moves cost 1 and sqrt 2 (no corner cutting, as
the grid A* of ``gridsearch.py``); the octile distance is the consistent heuristic. Keys that tie
in exact arithmetic are worked as ties (see the loop), or a node on the way could be left stale.

The grid is padded with one obstacle cell, so no move leaves it; nodes are padded indices
(``row * stride + col``). The queue is a binary heap of (k1, k2, node) with lazy deletion: a node's
live key is in ``key``, and an entry that disagrees with it is stale. The state lives in arrays the
host owns. 32-bit integers only. This module never starts Taichi.
"""

import numpy as np
import taichi as ti

INF = 1.0e308   # unreached (passed to the kernels as a float64: a literal there would be float32)
# istate[...]: heap size, initialised, last robot node, status; fstate[0]: km
SIZE, READY, LAST, STATUS = 0, 1, 2, 3
DONE, FULL, LIMIT = 0, 1, 2


@ti.func
def _octile(a: ti.i32, b: ti.i32, stride: ti.i32) -> ti.f64:
    dx = ti.abs(a % stride - b % stride)
    dy = ti.abs(a // stride - b // stride)
    return ti.cast(ti.max(dx, dy), ti.f64) + (ti.sqrt(ti.cast(2.0, ti.f64)) - 1.0) * ti.cast(ti.min(dx, dy), ti.f64)


@ti.func
def _cost(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), u: ti.i32, v: ti.i32, stride: ti.i32, big: ti.f64) -> ti.f64:
    """The move u -> v between 8-neighbours (``big`` when blocked or cutting a corner)."""
    c = big
    if cells[u] == 1 and cells[v] == 1:
        dx = v % stride - u % stride
        dy = v // stride - u // stride
        if dx == 0 or dy == 0:
            c = ti.cast(1.0, ti.f64)
        elif cells[u + dx] == 1 and cells[u + dy * stride] == 1:
            c = ti.sqrt(ti.cast(2.0, ti.f64))
    return c


@ti.func
def _ahead(a1: ti.f64, a2: ti.f64, b1: ti.f64, b2: ti.f64) -> ti.i32:
    return ti.cast(a1 < b1 or (a1 == b1 and a2 < b2), ti.i32)


@ti.func
def _put(heap_k: ti.types.ndarray(dtype=ti.f64, ndim=2), heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1), i: ti.i32,
         k1: ti.f64, k2: ti.f64, node: ti.i32):
    heap_k[i, 0] = k1
    heap_k[i, 1] = k2
    heap_node[i] = node


@ti.func
def _neighbour(u: ti.i32, k: ti.i32, stride: ti.i32) -> ti.i32:
    """Neighbour k (0..8, row by row, 4 = u itself) of node u."""
    return u + (k % 3 - 1) + (k // 3 - 1) * stride


@ti.func
def _push(heap_k: ti.types.ndarray(dtype=ti.f64, ndim=2), heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1),
          istate: ti.types.ndarray(dtype=ti.i32, ndim=1), k1: ti.f64, k2: ti.f64, node: ti.i32):
    if istate[SIZE] >= heap_node.shape[0]:
        istate[STATUS] = FULL
    else:
        i = istate[SIZE]
        istate[SIZE] += 1
        while i > 0 and _ahead(k1, k2, heap_k[(i - 1) // 2, 0], heap_k[(i - 1) // 2, 1]) == 1:
            up = (i - 1) // 2
            _put(heap_k, heap_node, i, heap_k[up, 0], heap_k[up, 1], heap_node[up])
            i = up
        _put(heap_k, heap_node, i, k1, k2, node)


@ti.func
def _pop(heap_k: ti.types.ndarray(dtype=ti.f64, ndim=2), heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1),
         istate: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    istate[SIZE] -= 1
    n = istate[SIZE]
    k1 = heap_k[n, 0]
    k2 = heap_k[n, 1]
    node = heap_node[n]
    i = 0
    while 2 * i + 1 < n:
        child = 2 * i + 1
        if child + 1 < n and _ahead(heap_k[child + 1, 0], heap_k[child + 1, 1], heap_k[child, 0], heap_k[child, 1]) == 1:
            child += 1
        if _ahead(heap_k[child, 0], heap_k[child, 1], k1, k2) == 0:
            break
        _put(heap_k, heap_node, i, heap_k[child, 0], heap_k[child, 1], heap_node[child])
        i = child
    _put(heap_k, heap_node, i, k1, k2, node)


@ti.func
def _update(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), g: ti.types.ndarray(dtype=ti.f64, ndim=1),
            rhs: ti.types.ndarray(dtype=ti.f64, ndim=1), key: ti.types.ndarray(dtype=ti.f64, ndim=2),
            heap_k: ti.types.ndarray(dtype=ti.f64, ndim=2), heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1),
            istate: ti.types.ndarray(dtype=ti.i32, ndim=1), km: ti.f64, u: ti.i32, start: ti.i32, goal: ti.i32,
            stride: ti.i32, big: ti.f64):
    """UpdateVertex(u): its rhs from its successors, then (re)queued while inconsistent."""
    if u != goal:
        best = big
        if cells[u] == 1:   # (a blocked cell has no moves: the padding's neighbours are never read)
            for k in ti.static(range(9)):
                if k != 4:
                    v = _neighbour(u, k, stride)
                    c = _cost(cells, u, v, stride, big)
                    if c < big:  # noqa: SIM102 (Taichi evaluates both sides of `and`)
                        if g[v] < big:
                            best = ti.min(best, c + g[v])
        rhs[u] = best
    if g[u] != rhs[u]:
        m = ti.min(g[u], rhs[u])
        k1 = m + _octile(start, u, stride) + km
        if key[u, 0] != k1 or key[u, 1] != m:   # (queued with this very key already: its entry stands)
            key[u, 0] = k1
            key[u, 1] = m
            _push(heap_k, heap_node, istate, k1, m, u)
    else:
        key[u, 0] = -1.0   # not queued: every entry of u is stale


@ti.kernel
def _kernel_dstar(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), changed: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  n_changed: ti.i32,
                  g: ti.types.ndarray(dtype=ti.f64, ndim=1), rhs: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  key: ti.types.ndarray(dtype=ti.f64, ndim=2), heap_k: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1), istate: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  fstate: ti.types.ndarray(dtype=ti.f64, ndim=1), start: ti.i32, goal: ti.i32, stride: ti.i32,
                  budget: ti.i32, big: ti.f64):
    ti.loop_config(serialize=True)
    for _ in range(1):
        istate[STATUS] = DONE
        if istate[READY] == 0:
            istate[READY] = 1
            istate[LAST] = start
            rhs[goal] = 0.0
            _update(cells, g, rhs, key, heap_k, heap_node, istate, fstate[0], goal, start, goal, stride, big)
        fstate[0] += _octile(istate[LAST], start, stride)
        istate[LAST] = start
        km = fstate[0]
        for j in range(n_changed):
            for k in range(9):
                u = _neighbour(changed[j], k, stride)
                if cells[u] == 1 or g[u] < big or rhs[u] < big:
                    _update(cells, g, rhs, key, heap_k, heap_node, istate, km, u, start, goal, stride, big)
        expanded = 0
        while istate[SIZE] > 0 and istate[STATUS] == DONE:
            u = heap_node[0]
            k1 = heap_k[0, 0]
            k2 = heap_k[0, 1]
            if key[u, 0] != k1 or key[u, 1] != k2:
                _pop(heap_k, heap_node, istate)   # stale
                continue
            # Done when the robot is consistent and the front's first key is past the robot's (its
            # heuristic to itself is 0). Keys that tie in exact arithmetic may differ in the last bit
            # (g + h summed in another order), so a first key within 1e-9 of the robot's is worked too.
            s1 = ti.min(g[start], rhs[start]) + km
            if k1 > s1 + 1e-9 * ti.max(1.0, ti.abs(s1)) and rhs[start] == g[start]:
                break
            if expanded >= budget:
                istate[STATUS] = LIMIT
                break
            expanded += 1
            m_u = ti.min(g[u], rhs[u])
            n1 = m_u + _octile(start, u, stride) + km
            if _ahead(k1, k2, n1, m_u) == 1:
                _pop(heap_k, heap_node, istate)
                key[u, 0] = n1
                key[u, 1] = m_u
                _push(heap_k, heap_node, istate, n1, m_u, u)
            elif g[u] > rhs[u]:
                g[u] = rhs[u]
                key[u, 0] = -1.0
                _pop(heap_k, heap_node, istate)
                for k in range(9):
                    if k != 4:
                        _update(cells, g, rhs, key, heap_k, heap_node, istate, km,
                                _neighbour(u, k, stride), start, goal, stride, big)
            else:
                g[u] = big
                key[u, 0] = -1.0   # its entry goes: the update below queues it again if need be
                _pop(heap_k, heap_node, istate)
                for k in range(9):
                    _update(cells, g, rhs, key, heap_k, heap_node, istate, km,
                            _neighbour(u, k, stride), start, goal, stride, big)


@ti.kernel
def _kernel_walk(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), g: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 path: ti.types.ndarray(dtype=ti.i32, ndim=1), out: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 start: ti.i32, goal: ti.i32, stride: ti.i32, big: ti.f64):
    """The path from ``start`` down g to ``goal`` (each step to the neighbour with the least move +
    g, ties to the first in scan order): ``out[0]`` its length in nodes, 0 when there is none."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        u = start
        path[0] = u
        count = 1
        while u != goal and count < path.shape[0]:
            best = big
            nxt = -1
            if cells[u] == 1:
                for k in ti.static(range(9)):
                    if k != 4:
                        v = _neighbour(u, k, stride)
                        c = _cost(cells, u, v, stride, big)
                        if c < big:  # noqa: SIM102
                            if c + g[v] < best:
                                best = c + g[v]
                                nxt = v
            if nxt < 0:
                count = 0
                break
            u = nxt
            path[count] = u
            count += 1
        if u != goal:
            count = 0
        out[0] = count


def replan(cells, changed, n_changed: int, g, rhs, key, heap_k, heap_node, istate, fstate, start: int, goal: int,
           stride: int, budget: int) -> int:
    """One call of the search (``search/incremental.py`` holds the arrays): returns the status, DONE,
    FULL (the heap needs more room; rebuild it from ``key``) or LIMIT (``budget`` expansions spent)."""
    _kernel_dstar(cells, changed, int(n_changed), g, rhs, key, heap_k, heap_node, istate, fstate, int(start), int(goal),
                  int(stride), int(budget), INF)
    return int(istate[STATUS])


def walk(cells, g, path, start: int, goal: int, stride: int) -> int:
    """The path's node count written into ``path`` (0: none)."""
    out = np.zeros(1, dtype=np.int32)
    _kernel_walk(cells, g, path, out, int(start), int(goal), int(stride), INF)
    return int(out[0])
