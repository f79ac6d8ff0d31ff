"""The kernel adapters of the compiled grid searches: A* (``kernels/gridsearch.py``), the compiled
twin of ``core._search_grid_one``, and MNHS with several neurons (``kernels/bands.py``), that of
``core._search``; each with the same result as its twin.

A search runs in slices of ``SLICE`` expansions or steps (about 15 ms here), so ``interrupt`` is
polled before the first and between them (the Python loops poll every 1024); its open list starts
at four entries a cell of the grid's side and doubles when a slice finds it full.
"""

import math

import numpy as np

from mnhs_taichi.search.core import Found, SearchInterrupted, _finished

SLICE = 1 << 16


def available(warn: bool = False) -> bool:
    """Is Taichi running (or will it start) on the CPU backend, where a serial kernel is native
    code? On a GPU a serial kernel is one thread, and Vulkan devices may lack the float64 its heap
    needs (lavapipe's does: the search finds nothing there), so the host's loop is used instead;
    ``warn``: say so once, as a :class:`~mnhs_taichi.runtime.BackendWarning`."""
    import warnings

    from mnhs_taichi.runtime import BackendWarning, ensure_started, on_cpu

    running = ensure_started()
    if on_cpu():
        return True
    if warn:
        warnings.warn(f"the compiled grid search runs on the CPU backend only; on {running} the Python loop "
                      "(the same search) runs instead", BackendWarning, stacklevel=3)
    return False


def grid_astar(cells: np.ndarray, source: int, target: int, moves: list, stride: int, goal: tuple[int, int],
               squared: bool, heuristic, record: bool, interrupt=None) -> Found:
    """A* from node ``source`` to ``target`` of the padded grid ``cells`` (uint8, 1 = free, flat) of
    row length ``stride``. ``moves``: (offset, x-side offset, y-side offset, cost), a side offset 0
    for a straight move; ``goal``: the target's (x, y) in the padded grid, for the kernel's heuristic
    (``squared`` or Euclidean), which is the caller's ``heuristic(node)`` computed in the kernel."""
    from kernels import gridsearch as kernel

    cells, table, costs, g, parent, discovered = _start(cells, source, moves, interrupt)
    size = len(cells)
    closed = np.zeros(size, dtype=np.uint8)
    expanded = np.zeros(size, dtype=np.int32)
    heap = _entries(max(64, 4 * int(math.sqrt(size)) + len(moves)))
    heap[0][0], heap[1][0], heap[2][0], heap[3][0] = float(heuristic(source)), -0.0, 0, source
    state = np.array([1, 1, 0, 1, kernel.RUNNING], dtype=np.int32)

    def step() -> int:
        return kernel.astar_slice(cells, table, costs, g, parent, closed, heap, discovered, expanded, state,
                                  target, stride, goal, squared, SLICE)

    def grow() -> None:
        nonlocal heap, expanded
        if state[kernel.EXPANDED] >= len(expanded):
            expanded = np.concatenate([expanded, np.zeros(len(expanded), np.int32)])
        heap = [np.concatenate([part, np.zeros(len(part), part.dtype)]) for part in heap]

    status = in_slices(kernel, step, grow, interrupt)
    done, seen = int(state[kernel.EXPANDED]), int(state[kernel.DISCOVERED])
    trace = None
    if record:   # (step, neuron, node) rows, as the Python loop records them
        trace = np.stack([np.arange(done), np.zeros(done, np.int64), expanded[:done]], axis=1)
    return _finished(status == kernel.FOUND, source, target, g, parent, done, discovered[:seen], trace)


def grid_mnhs(cells: np.ndarray, source: int, target: int, moves: list, stride: int, goal: tuple[int, int],
              squared: bool, heuristic, alpha: int, stop: str, record: bool, interrupt=None) -> Found:
    """MNHS with ``alpha`` neurons from ``source`` to ``target``, the arguments as :func:`grid_astar`'s;
    ``stop``: ``"optimal"`` or ``"first"``, as ``core._search`` takes it."""
    from kernels import bands as kernel

    cells, table, costs, g, parent, discovered = _start(cells, source, moves, interrupt)
    size = len(cells)
    mark = np.zeros(size, dtype=np.uint8)
    seq_of = np.zeros(size, dtype=np.int32)
    trace = np.zeros((size, 3), dtype=np.int32)
    count = max(2 * alpha * len(moves) + 2, 4 * int(math.sqrt(size)) // kernel.BLOCK)
    # Block 0 holds the source's entry (its start 0, its end 1, first in the directory); the
    # others are spare.
    pool = _entries(count * kernel.BLOCK)
    pool[0][0], pool[1][0], pool[2][0], pool[3][0] = float(heuristic(source)), 0.0, 0, source
    blocks = [np.zeros(count, np.int32) for _ in range(4)]   # start, end, directory, spare
    blocks[1][0] = 1
    blocks[3][:count - 1] = np.arange(1, count)
    state = np.array([1, 1, 0, 1, kernel.RUNNING, 0, 1, count - 1], dtype=np.int32)
    mark[source] = kernel.OPEN
    taken = np.zeros((alpha, 4), np.float64)
    arguments = (table, costs, g, parent, mark, seq_of)

    def step() -> int:
        return kernel.mnhs_slice(cells, *arguments, pool, blocks, taken, discovered, trace, state, target,
                                 stride, goal, squared, alpha, stop == "first", SLICE)

    def grow() -> None:
        nonlocal trace, pool, blocks
        if state[kernel.EXPANDED] + alpha > len(trace):
            trace = np.concatenate([trace, np.zeros_like(trace)])
        if state[kernel.FREE] < alpha * len(moves) + 1:
            old = len(blocks[0])
            pool = [np.concatenate([part, np.zeros_like(part)]) for part in pool]
            kept = blocks[3][:state[kernel.FREE]]
            spare = np.concatenate([kept, np.arange(old, 2 * old, dtype=np.int32)])
            blocks = [np.concatenate([part, np.zeros_like(part)]) for part in blocks[:3]] + [
                np.concatenate([spare, np.zeros(2 * old - len(spare), np.int32)])]
            state[kernel.FREE] += old

    status = in_slices(kernel, step, grow, interrupt)
    done, seen = int(state[kernel.EXPANDED]), int(state[kernel.DISCOVERED])
    rows = trace[:done].astype(np.int64) if record else None
    return _finished(status == kernel.FOUND, source, target, g, parent, done, discovered[:seen], rows)


def in_slices(kernel, step, grow, interrupt) -> int:
    """Run a sliced search to its end: ``step()`` runs one slice and returns ``kernel``'s status;
    on GROW ``grow()`` makes room first, on PAUSED ``interrupt`` is polled (:class:`SearchInterrupted`
    when it returns True). Returns the final status (FOUND or EXHAUSTED)."""
    while True:
        status = step()
        if status == kernel.GROW:
            grow()
        elif status == kernel.PAUSED:
            if interrupt is not None and interrupt():
                raise SearchInterrupted
        else:
            return status


def _start(cells: np.ndarray, source: int, moves: list, interrupt):
    """What both searches start from: the grid, the move table and costs, g, parent and the
    discovery order (the source first); ``interrupt`` polled before the first expansion, as the
    Python loops do."""
    size = len(cells)
    table = np.array([(o, x, y) for o, x, y, _ in moves], dtype=np.int32).reshape(-1, 3)
    costs = np.array([c for *_, c in moves], dtype=np.float64)
    g = np.full(size, math.inf)
    parent = np.full(size, -1, dtype=np.int32)
    discovered = np.zeros(size + 1, dtype=np.int32)
    g[source] = 0.0
    discovered[0] = source
    if interrupt is not None and interrupt():
        raise SearchInterrupted
    return np.ascontiguousarray(cells, dtype=np.uint8), table, costs, g, parent, discovered


def _entries(capacity: int) -> list:
    """Room for ``capacity`` open-list entries: (f, -g, seq, node) arrays."""
    return [np.zeros(capacity, np.float64), np.zeros(capacity, np.float64), np.zeros(capacity, np.int32),
            np.zeros(capacity, np.int32)]
