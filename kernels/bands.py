"""Grid MNHS with ``alpha`` neurons (section III) as one serial Taichi kernel: native code on the CPU.

The search is ``search/core.py``'s ``_search`` step for step. Its open list, a list kept sorted,
becomes an ordered list of blocks (as ``sortedcontainers`` keeps one): entries ``(f, -g, seq, node)``
in ascending order, held in blocks of up to ``BLOCK`` sorted entries each (a block's entries lie
between ``start`` and ``end`` of its slots) and a directory of the blocks in order. Finding an entry
is a binary search over the blocks' first entries, then one in the block; an insert or a delete
moves the shorter side of one block; a full block splits in two. The neurons' band minima ("the first entry with f >= lo") are
the same two searches on f alone. Entries are unique by ``seq``, so the kernel takes the same
entries in the same steps, expands the same nodes and returns the same path as the Python core.

The state lives in ndarrays the host owns, so a search runs in slices of ``budget`` steps and its
pool of blocks can grow between slices. 32-bit integers only. This module never starts Taichi.
"""

import taichi as ti

from kernels.gridsearch import EXHAUSTED, FOUND, GROW, PAUSED, RUNNING, _before, _func_heuristic

BLOCK = 64
NEW, OPEN, CLOSED = 0, 1, 2
# state[...]: entries, the next seq, nodes expanded, nodes discovered, the status, steps taken,
# blocks in the directory, free blocks
SIZE, SEQ, EXPANDED, DISCOVERED, STATUS, STEP, BLOCKS, FREE = range(8)


@ti.func
def _first(b: ti.i32, start: ti.template()) -> ti.i32:
    return b * BLOCK + start[b]


@ti.func
def _locate(f: ti.f64, mg: ti.f64, s: ti.i32, ef: ti.template(), em: ti.template(), es: ti.template(),
            start: ti.template(), blocks: ti.template(), count: ti.i32) -> ti.i32:
    """The directory index of the block a key belongs in: the last whose first entry is not after it."""
    lo = 0
    hi = count - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        at = _first(blocks[mid], start)
        if _before(f, mg, s, ef[at], em[at], es[at]) == 1:
            hi = mid - 1
        else:
            lo = mid
    return lo


@ti.func
def _position(b: ti.i32, f: ti.f64, mg: ti.f64, s: ti.i32, ef: ti.template(), em: ti.template(),
              es: ti.template(), start: ti.template(), end: ti.template()) -> ti.i32:
    """The slot of the first entry of block ``b`` that is not before the key."""
    lo = b * BLOCK + start[b]
    hi = b * BLOCK + end[b]
    while lo < hi:
        mid = (lo + hi) // 2
        if _before(ef[mid], em[mid], es[mid], f, mg, s) == 1:
            lo = mid + 1
        else:
            hi = mid
    return lo


@ti.func
def _move(to: ti.i32, at: ti.i32, ef: ti.template(), em: ti.template(), es: ti.template(), en: ti.template()):
    ef[to] = ef[at]
    em[to] = em[at]
    es[to] = es[at]
    en[to] = en[at]


@ti.func
def _insert(f: ti.f64, mg: ti.f64, s: ti.i32, node: ti.i32, ef: ti.template(), em: ti.template(),
            es: ti.template(), en: ti.template(), start: ti.template(), end: ti.template(),
            blocks: ti.template(), spare: ti.template(), state: ti.template()):
    if state[BLOCKS] == 0:   # the first block
        state[FREE] -= 1
        b = spare[state[FREE]]
        start[b] = 0
        end[b] = 0
        blocks[0] = b
        state[BLOCKS] = 1
    d = _locate(f, mg, s, ef, em, es, start, blocks, state[BLOCKS])
    b = blocks[d]
    base = b * BLOCK
    p = _position(b, f, mg, s, ef, em, es, start, end)
    if start[b] > 0 and p - (base + start[b]) < base + end[b] - p:   # the shorter side moves: the front
        for i in range(base + start[b] - 1, p - 1):
            _move(i, i + 1, ef, em, es, en)
        start[b] -= 1
        p -= 1
    else:
        if end[b] == BLOCK:   # no room at the end: the entries move to the block's front first
            shift = start[b]
            for i in range(end[b] - shift):
                _move(base + i, base + shift + i, ef, em, es, en)
            end[b] -= shift
            start[b] = 0
            p -= shift
        i = base + end[b]
        while i > p:
            _move(i, i - 1, ef, em, es, en)
            i -= 1
        end[b] += 1
    ef[p] = f
    em[p] = mg
    es[p] = s
    en[p] = node
    state[SIZE] += 1
    if end[b] - start[b] == BLOCK:   # full: its upper half becomes a new block after it
        state[FREE] -= 1
        c = spare[state[FREE]]
        half = BLOCK // 2
        for j in range(BLOCK - half):
            _move(c * BLOCK + j, base + start[b] + half + j, ef, em, es, en)
        start[c] = 0
        end[c] = BLOCK - half
        end[b] = start[b] + half
        k = state[BLOCKS]
        while k > d + 1:
            blocks[k] = blocks[k - 1]
            k -= 1
        blocks[d + 1] = c
        state[BLOCKS] += 1


@ti.func
def _remove(f: ti.f64, mg: ti.f64, s: ti.i32, ef: ti.template(), em: ti.template(), es: ti.template(),
            en: ti.template(), start: ti.template(), end: ti.template(), blocks: ti.template(),
            spare: ti.template(), state: ti.template()):
    """Delete the entry with this key (it is in the list)."""
    d = _locate(f, mg, s, ef, em, es, start, blocks, state[BLOCKS])
    b = blocks[d]
    p = _position(b, f, mg, s, ef, em, es, start, end)
    first = b * BLOCK + start[b]
    if p - first < b * BLOCK + end[b] - p:   # the shorter side moves: the front
        i = p
        while i > first:
            _move(i, i - 1, ef, em, es, en)
            i -= 1
        start[b] += 1
    else:
        for i in range(p, b * BLOCK + end[b] - 1):
            _move(i, i + 1, ef, em, es, en)
        end[b] -= 1
    state[SIZE] -= 1
    if start[b] == end[b]:   # empty: out of the directory, back to the spare blocks
        for k in range(d, state[BLOCKS] - 1):
            blocks[k] = blocks[k + 1]
        state[BLOCKS] -= 1
        spare[state[FREE]] = b
        state[FREE] += 1


@ti.func
def _first_from(lo_f: ti.f64, ef: ti.template(), start: ti.template(), end: ti.template(),
                blocks: ti.template(), count: ti.i32) -> ti.i32:
    """The slot of the first entry with f >= ``lo_f``, or -1 when there is none."""
    lo = 0
    hi = count
    while lo < hi:   # the first block whose last entry has f >= lo_f
        mid = (lo + hi) // 2
        b = blocks[mid]
        if ef[b * BLOCK + end[b] - 1] < lo_f:
            lo = mid + 1
        else:
            hi = mid
    slot = -1
    if lo < count:
        b = blocks[lo]
        first = b * BLOCK + start[b]
        last = b * BLOCK + end[b]
        while first < last:
            mid = (first + last) // 2
            if ef[mid] < lo_f:
                first = mid + 1
            else:
                last = mid
        slot = first
    return slot


@ti.kernel
def _kernel_mnhs(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), moves: ti.types.ndarray(dtype=ti.i32, ndim=2),
                 costs: ti.types.ndarray(dtype=ti.f64, ndim=1), g: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 parent: ti.types.ndarray(dtype=ti.i32, ndim=1), mark: ti.types.ndarray(dtype=ti.u8, ndim=1),
                 seq_of: ti.types.ndarray(dtype=ti.i32, ndim=1), ef: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 em: ti.types.ndarray(dtype=ti.f64, ndim=1), es: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 en: ti.types.ndarray(dtype=ti.i32, ndim=1), start: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 end: ti.types.ndarray(dtype=ti.i32, ndim=1), blocks: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 spare: ti.types.ndarray(dtype=ti.i32, ndim=1), taken: ti.types.ndarray(dtype=ti.f64, ndim=2),
                 discovered: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 trace: ti.types.ndarray(dtype=ti.i32, ndim=2), state: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 target: ti.i32, stride: ti.i32, goal_x: ti.i32, goal_y: ti.i32, squared: ti.i32,
                 alpha: ti.i32, first_stops: ti.i32, budget: ti.i32):
    ti.loop_config(serialize=True)
    for _ in range(1):
        count = moves.shape[0]
        steps = 0
        state[STATUS] = RUNNING
        while state[STATUS] == RUNNING:
            if state[SIZE] == 0:
                state[STATUS] = EXHAUSTED
            elif state[FREE] < alpha * count + 1 or state[EXPANDED] + alpha > trace.shape[0]:
                state[STATUS] = GROW
            elif steps >= budget:
                state[STATUS] = PAUSED
            else:
                # The neurons' entries: the best, then each band's first (core._take); ``taken`` holds
                # them as (f, -g, seq, node) rows, the two integers exact in float64.
                at = _first(blocks[0], start)
                last = blocks[state[BLOCKS] - 1]
                fmin = ef[at]
                fmax = ef[last * BLOCK + end[last] - 1]
                taken[0, 0], taken[0, 1], taken[0, 2], taken[0, 3] = ef[at], em[at], es[at], en[at]
                n = 1
                if alpha > 1 and fmax > fmin:
                    width = (fmax - fmin) / alpha
                    for k in range(1, alpha):
                        lo_f = fmin + k * width
                        slot = _first_from(lo_f, ef, start, end, blocks, state[BLOCKS])
                        fresh = slot >= 0
                        if fresh:
                            for j in range(n):
                                if ti.cast(taken[j, 2], ti.i32) == es[slot]:
                                    fresh = False
                        if fresh and (k == alpha - 1 or ef[slot] < lo_f + width):
                            taken[n, 0], taken[n, 1] = ef[slot], em[slot]
                            taken[n, 2], taken[n, 3] = es[slot], en[slot]
                            n += 1
                reached = -1
                for j in range(n):
                    if ti.cast(taken[j, 3], ti.i32) == target:
                        reached = j
                if reached == 0 or (reached > 0 and first_stops == 1):
                    state[STATUS] = FOUND
                else:
                    if reached > 0:   # only neuron 1 may end an optimal search: the goal stays open
                        for j in range(reached, n - 1):
                            for c in ti.static(range(4)):
                                taken[j, c] = taken[j + 1, c]
                        n -= 1
                    for j in range(n):
                        _remove(taken[j, 0], taken[j, 1], ti.cast(taken[j, 2], ti.i32), ef, em, es, en, start,
                                end, blocks, spare, state)
                        mark[ti.cast(taken[j, 3], ti.i32)] = CLOSED
                    for neuron in range(n):
                        node = ti.cast(taken[neuron, 3], ti.i32)
                        if mark[node] == CLOSED:   # else an earlier neuron re-opened it with a better g
                            done = state[EXPANDED]
                            trace[done, 0] = state[STEP]
                            trace[done, 1] = neuron
                            trace[done, 2] = node
                            state[EXPANDED] = done + 1
                            g_node = g[node]
                            for m in range(count):
                                nb = node + moves[m, 0]
                                side_x = moves[m, 1]
                                side_y = moves[m, 2]
                                if cells[nb] != 0 and (side_x == 0 or (cells[node + side_x] != 0
                                                                       and cells[node + side_y] != 0)):
                                    g_new = g_node + costs[m]
                                    g_old = g[nb]
                                    if g_new < g_old:
                                        h = _func_heuristic(nb, stride, goal_x, goal_y, squared)
                                        if mark[nb] == OPEN:
                                            _remove(g_old + h, -g_old, seq_of[nb], ef, em, es, en, start, end,
                                                    blocks, spare, state)
                                        elif mark[nb] == NEW:
                                            discovered[state[DISCOVERED]] = nb
                                            state[DISCOVERED] += 1
                                        g[nb] = g_new
                                        parent[nb] = node
                                        mark[nb] = OPEN
                                        seq = state[SEQ]
                                        seq_of[nb] = seq
                                        _insert(g_new + h, -g_new, seq, nb, ef, em, es, en, start, end,
                                                blocks, spare, state)
                                        state[SEQ] = seq + 1
                    state[STEP] += 1
                    steps += 1


def mnhs_slice(cells, moves, costs, g, parent, mark, seq_of, pool, blocks, taken, discovered, trace, state,
               target: int, stride: int, goal: tuple[int, int], squared: bool, alpha: int, first_stops: bool,
               budget: int) -> int:
    """Run the search of ``state`` for at most ``budget`` more steps; returns its status (FOUND,
    EXHAUSTED, GROW: the pool of blocks or the trace needs more room first, PAUSED). ``pool``: the
    entries' (f, -g, seq, node) arrays; ``blocks``: (start, end, directory, spare) arrays."""
    _kernel_mnhs(cells, moves, costs, g, parent, mark, seq_of, *pool, *blocks, taken, discovered, trace,
                 state, int(target), int(stride), int(goal[0]), int(goal[1]), int(squared), int(alpha),
                 int(first_stops), int(budget))
    return int(state[STATUS])
