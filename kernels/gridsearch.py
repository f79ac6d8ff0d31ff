"""Grid A* (MNHS with one neuron) as one serial Taichi kernel: native code on the CPU backend.

The search is ``search/core.py``'s ``_search_grid_one`` step for step: a binary heap of entries
``(f, -g, seq, node)`` with lazy deletion, the moves of a padded grid (straight, diagonal with both
sides free, and the (2, 1) moves with the two cells their segment crosses free), float64 costs and
heuristic. Entries are unique by ``seq``, so any binary heap pops them in the same order, and the
kernel expands the same nodes in the same order and returns the same path as the Python loop.

The state lives in ndarrays the host owns, so a search runs in slices of ``budget`` expansions (the
host polls for an interrupt between them) and its heap can grow between slices. 32-bit integers only
(Vulkan devices without ``shaderInt64`` refuse 64-bit ones). This module never starts Taichi.
"""

import taichi as ti

RUNNING, FOUND, EXHAUSTED, GROW, PAUSED = 0, 1, 2, 3, 4
# state[...]: the heap's size, the next seq, nodes expanded, nodes discovered, the status
SIZE, SEQ, EXPANDED, DISCOVERED, STATUS = 0, 1, 2, 3, 4


@ti.func
def _before(f_a: ti.f64, mg_a: ti.f64, s_a: ti.i32, f_b: ti.f64, mg_b: ti.f64, s_b: ti.i32) -> ti.i32:
    """Is entry a ahead of entry b: (f, -g, seq) in lexicographic order."""
    ahead = 0
    if f_a < f_b:
        ahead = 1
    elif f_a == f_b:
        if mg_a < mg_b:
            ahead = 1
        elif mg_a == mg_b and s_a < s_b:
            ahead = 1
    return ahead


@ti.func
def _func_heuristic(node: ti.i32, stride: ti.i32, goal_x: ti.i32, goal_y: ti.i32, squared: ti.i32) -> ti.f64:
    dx = node % stride - goal_x
    dy = node // stride - goal_y
    d2 = ti.cast(dx * dx + dy * dy, ti.f64)
    h = d2
    if squared == 0:
        h = ti.sqrt(d2)   # correctly rounded, as Python's hypot of two integers
    return h


@ti.kernel
def _kernel_astar(cells: ti.types.ndarray(dtype=ti.u8, ndim=1), moves: ti.types.ndarray(dtype=ti.i32, ndim=2),
                  costs: ti.types.ndarray(dtype=ti.f64, ndim=1), g: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  parent: ti.types.ndarray(dtype=ti.i32, ndim=1), closed: ti.types.ndarray(dtype=ti.u8, ndim=1),
                  heap_f: ti.types.ndarray(dtype=ti.f64, ndim=1), heap_mg: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  heap_seq: ti.types.ndarray(dtype=ti.i32, ndim=1), heap_node: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  discovered: ti.types.ndarray(dtype=ti.i32, ndim=1), expanded: ti.types.ndarray(dtype=ti.i32, ndim=1),
                  state: ti.types.ndarray(dtype=ti.i32, ndim=1), target: ti.i32, stride: ti.i32, goal_x: ti.i32,
                  goal_y: ti.i32, squared: ti.i32, budget: ti.i32, unseen: ti.f64):
    ti.loop_config(serialize=True)
    for _ in range(1):
        size = state[SIZE]
        seq = state[SEQ]
        done = state[EXPANDED]
        seen = state[DISCOVERED]
        status = RUNNING
        steps = 0
        capacity = heap_f.shape[0]
        count = moves.shape[0]
        while status == RUNNING:
            if size == 0:
                status = EXHAUSTED
            elif size + count > capacity or done >= expanded.shape[0]:
                status = GROW
            elif steps >= budget:
                status = PAUSED
            else:
                # Pop the root, move the last entry there and sift it down.
                minus_g = heap_mg[0]
                node = heap_node[0]
                size -= 1
                if size > 0:
                    f_last = heap_f[size]
                    mg_last = heap_mg[size]
                    s_last = heap_seq[size]
                    n_last = heap_node[size]
                    at = 0
                    sifting = 1
                    while sifting == 1:
                        child = 2 * at + 1
                        if child >= size:
                            sifting = 0
                        else:
                            f_c = heap_f[child]
                            mg_c = heap_mg[child]
                            s_c = heap_seq[child]
                            right = child + 1
                            if right < size:
                                f_r = heap_f[right]
                                mg_r = heap_mg[right]
                                s_r = heap_seq[right]
                                if _before(f_r, mg_r, s_r, f_c, mg_c, s_c) == 1:
                                    child = right
                                    f_c = f_r
                                    mg_c = mg_r
                                    s_c = s_r
                            if _before(f_c, mg_c, s_c, f_last, mg_last, s_last) == 1:
                                heap_f[at] = f_c
                                heap_mg[at] = mg_c
                                heap_seq[at] = s_c
                                heap_node[at] = heap_node[child]
                                at = child
                            else:
                                sifting = 0
                    heap_f[at] = f_last
                    heap_mg[at] = mg_last
                    heap_seq[at] = s_last
                    heap_node[at] = n_last
                g_node = -minus_g
                if g_node == g[node] and closed[node] == 0:   # else stale: reached again, or expanded
                    if node == target:
                        status = FOUND
                    else:
                        closed[node] = 1
                        expanded[done] = node
                        done += 1
                        steps += 1
                        for m in range(count):
                            nb = node + moves[m, 0]
                            side_x = moves[m, 1]
                            side_y = moves[m, 2]
                            if cells[nb] != 0 and (side_x == 0 or (cells[node + side_x] != 0
                                                                   and cells[node + side_y] != 0)):
                                g_new = g_node + costs[m]
                                if g_new < g[nb]:
                                    if g[nb] > unseen:   # still inf: found for the first time
                                        discovered[seen] = nb
                                        seen += 1
                                    g[nb] = g_new
                                    parent[nb] = node
                                    closed[nb] = 0
                                    f_new = g_new + _func_heuristic(nb, stride, goal_x, goal_y, squared)
                                    # Push: sift the new entry up from the end.
                                    at = size
                                    size += 1
                                    rising = 1
                                    while rising == 1:
                                        if at == 0:
                                            rising = 0
                                        else:
                                            up = (at - 1) // 2
                                            if _before(f_new, -g_new, seq, heap_f[up], heap_mg[up], heap_seq[up]) == 1:
                                                heap_f[at] = heap_f[up]
                                                heap_mg[at] = heap_mg[up]
                                                heap_seq[at] = heap_seq[up]
                                                heap_node[at] = heap_node[up]
                                                at = up
                                            else:
                                                rising = 0
                                    heap_f[at] = f_new
                                    heap_mg[at] = -g_new
                                    heap_seq[at] = seq
                                    heap_node[at] = nb
                                    seq += 1
        state[SIZE] = size
        state[SEQ] = seq
        state[EXPANDED] = done
        state[DISCOVERED] = seen
        state[STATUS] = status


def astar_slice(cells, moves, costs, g, parent, closed, heap, discovered, expanded, state, target: int, stride: int,
                goal: tuple[int, int], squared: bool, budget: int) -> int:
    """Run the search of ``state`` for at most ``budget`` more expansions; returns its status
    (FOUND, EXHAUSTED, GROW: the heap needs more room first, PAUSED)."""
    heap_f, heap_mg, heap_seq, heap_node = heap
    _kernel_astar(cells, moves, costs, g, parent, closed, heap_f, heap_mg, heap_seq, heap_node, discovered,
                  expanded, state, int(target), int(stride), int(goal[0]), int(goal[1]), int(squared), int(budget),
                  1.0e308)
    return int(state[STATUS])
