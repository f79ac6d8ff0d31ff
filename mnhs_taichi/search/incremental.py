"""D* Lite on the 8-connected grid (``kernels/dstar.py``): the incremental re-planner robots use,
kept between calls so that a re-plan costs what changed, not a new search.

``DStarLite(free, goal)`` fixes the goal; each ``plan(free, start)`` hands the grid as it is now and
the robot's cell, and answers the optimal 8-connected path (moves 1 and sqrt 2, no corner cutting,
as ``mnhs_grid``'s) from the robot to the goal, or None. The kernel sees only the cells that
changed since the last call.
"""

import numpy as np

BUDGET = 1 << 30     # expansions a call may take (a 1000 x 1000 grid has 10^6 cells)


class DStarLite:
    def __init__(self, free: np.ndarray, goal):
        from kernels import dstar

        self._kernel = dstar
        self.shape = free.shape
        self.stride = free.shape[1] + 2
        self.cells = self._padded(free)
        n = len(self.cells)
        self.g, self.rhs = np.full(n, dstar.INF), np.full(n, dstar.INF)
        self.key = np.full((n, 2), -1.0)
        self.heap_k, self.heap_node = np.zeros((max(n // 8, 1024), 2)), np.zeros(max(n // 8, 1024), dtype=np.int32)
        self.istate, self.fstate = np.zeros(4, dtype=np.int32), np.zeros(1)
        self.path = np.zeros(n, dtype=np.int32)
        self.goal = self._node(goal)

    def _padded(self, free: np.ndarray) -> np.ndarray:
        if free.shape != self.shape:
            raise ValueError(f"the grid is {free.shape}, the search's {self.shape}")
        return np.ascontiguousarray(np.pad(np.asarray(free, dtype=np.uint8), 1).ravel())

    def _node(self, cell) -> int:
        return (int(cell[1]) + 1) * self.stride + int(cell[0]) + 1

    def plan(self, free: np.ndarray, start) -> np.ndarray | None:
        """(K, 2) int cells (x, y) from ``start`` to the goal on ``free`` now, or None."""
        cells = self._padded(free)
        changed = np.flatnonzero(cells != self.cells).astype(np.int32)
        self.cells = cells
        source = self._node(start)
        while True:
            status = self._kernel.replan(cells, changed if len(changed) else np.zeros(1, dtype=np.int32), len(changed),
                                         self.g, self.rhs, self.key, self.heap_k, self.heap_node, self.istate,
                                         self.fstate, source, self.goal, self.stride, BUDGET)
            changed = np.zeros(0, dtype=np.int32)
            if status != self._kernel.FULL:
                break
            self._regrow()
        count = self._kernel.walk(cells, self.g, self.path, source, self.goal, self.stride)
        if count == 0:
            return None
        nodes = self.path[:count]
        return np.stack([nodes % self.stride - 1, nodes // self.stride - 1], axis=1)

    def _regrow(self) -> None:
        """The heap rebuilt from the live keys alone (a sorted array is a binary heap): room for four
        times as many entries as there are live ones, and never less than it had while they fill
        under half of it."""
        queued = np.flatnonzero(self.key[:, 0] >= 0.0)
        order = queued[np.lexsort((self.key[queued, 1], self.key[queued, 0]))]
        size = max(4 * len(order) + 1024, len(self.heap_node) if 2 * len(order) < len(self.heap_node) else 0)
        self.heap_k, self.heap_node = np.zeros((size, 2)), np.zeros(size, dtype=np.int32)
        self.heap_k[:len(order)] = self.key[order]
        self.heap_node[:len(order)] = order
        self.istate[self._kernel.SIZE] = len(order)
