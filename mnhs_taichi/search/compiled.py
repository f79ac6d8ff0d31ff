"""The kernel adapter of the compiled grid A* (``kernels/gridsearch.py``): the host side of
``core._search_grid_one``'s compiled twin, with the same result.

The search runs in slices of ``SLICE`` expansions (about 15 ms here), so ``interrupt`` is polled
before the first and between them (the Python loop polls every 1024), and its heap starts at four
entries a cell of the grid's side and doubles when a slice finds it full.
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

    size = len(cells)
    table = np.array([(o, x, y) for o, x, y, _ in moves], dtype=np.int32).reshape(-1, 3)
    costs = np.array([c for *_, c in moves], dtype=np.float64)
    g = np.full(size, math.inf)
    parent = np.full(size, -1, dtype=np.int32)
    closed = np.zeros(size, dtype=np.uint8)
    discovered = np.zeros(size + 1, dtype=np.int32)
    expanded = np.zeros(size, dtype=np.int32)
    capacity = max(64, 4 * int(math.sqrt(size)) + len(moves))
    heap = [np.zeros(capacity, np.float64), np.zeros(capacity, np.float64), np.zeros(capacity, np.int32),
            np.zeros(capacity, np.int32)]
    g[source] = 0.0
    h = float(heuristic(source))
    heap[0][0], heap[1][0], heap[2][0], heap[3][0] = h, -0.0, 0, source
    discovered[0] = source
    state = np.array([1, 1, 0, 1, kernel.RUNNING], dtype=np.int32)
    cells = np.ascontiguousarray(cells, dtype=np.uint8)
    if interrupt is not None and interrupt():   # polled before the first expansion, as the Python loop does
        raise SearchInterrupted
    while True:
        status = kernel.astar_slice(cells, table, costs, g, parent, closed, heap, discovered, expanded, state,
                                    target, stride, goal, squared, SLICE)
        if status == kernel.GROW:
            if state[kernel.EXPANDED] >= len(expanded):
                expanded = np.concatenate([expanded, np.zeros(len(expanded), np.int32)])
            heap = [np.concatenate([part, np.zeros(len(part), part.dtype)]) for part in heap]
        elif status == kernel.PAUSED:
            if interrupt is not None and interrupt():
                raise SearchInterrupted
        else:
            break
    done, seen = int(state[kernel.EXPANDED]), int(state[kernel.DISCOVERED])
    trace = None
    if record:   # (step, neuron, node) rows, as the Python loop records them
        trace = np.stack([np.arange(done), np.zeros(done, np.int64), expanded[:done]], axis=1)
    return _finished(status == kernel.FOUND, source, target, g, parent, done, discovered[:seen], trace)
