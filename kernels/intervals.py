"""The exact planner's interval search (``mnhs_taichi/exact/intervals.py``) as one serial kernel,
native code on the CPU backend; doubled padded coordinates, as ``corners.py``. ``portals``: every
run's portals to the row below (rows [0, M)), then above ([M, 2M)), each (the run beyond, low x,
high x), a run's in x order from ``offsets[k, 0]`` (below) and ``offsets[k, 1]`` (above).

A node is a root (a lattice point, or the start) with its g and an interval [xl, xr] on line
``LINE`` that the root sees, the run beyond entered in direction ``DIR`` (+1: toward +y). Other
kinds: the start (it sees its whole run: every portal above and below; not counted as expanded),
a walk (the root on the line, at a portal's end: it opens the run beyond and walks on along the
line), the goal (f the path's length) and a mark (a bend: never queued, a parent). Roots keep their
least g (``best``, one a lattice point); a node whose root was since reached shorter is dropped.
Slices of ``budget`` expansions; a stop for the host to grow the pool when fewer than ``reserve``
nodes are left. float64 and 32-bit integers; this module never starts Taichi.
"""

import taichi as ti

RUNNING, FOUND, EXHAUSTED, GROW, PAUSED = 0, 1, 2, 3, 4
SIZE, COUNT, EXPANDED, STATUS, FINAL = 0, 1, 2, 3, 4              # state[...]
INTERVAL, WALK_LEFT, WALK_RIGHT, GOAL, MARK, START = 0, 1, 2, 3, 4, 5   # a node's kind
RX, RY, LINE, DIR, RUN, KIND, PARENT, ENDS = 0, 1, 2, 3, 4, 5, 6, 7  # ints[node, ...]; ENDS: 1 left, 2 right
G, XL, XR = 0, 1, 2                                                # reals[node, ...]
EPS = 1e-9   # doubled px: how near two interval ends count as one

I1 = ti.types.ndarray(dtype=ti.i32, ndim=1)
I2 = ti.types.ndarray(dtype=ti.i32, ndim=2)
F1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
F2 = ti.types.ndarray(dtype=ti.f64, ndim=2)


@ti.func
def _distance(ax: ti.f64, ay: ti.f64, bx: ti.f64, by: ti.f64) -> ti.f64:
    return ti.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))


@ti.func
def _estimate(rx: ti.f64, ry: ti.f64, xl: ti.f64, xr: ti.f64, line: ti.f64, d: ti.i32, tx: ti.f64,
              ty: ti.f64) -> ti.f64:
    """The shortest way from the root through [xl, xr] on ``line`` to the goal (mirrored in the line
    where it lies on the root's side): Polyanya's heuristic."""
    goal_y = ty
    if (ty - line) * d < 0:
        goal_y = 2.0 * line - ty
    cross = rx + (tx - rx) * (line - ry) / (goal_y - ry)
    h = _distance(rx, ry, tx, goal_y)
    if cross < xl or cross > xr:
        p = ti.min(ti.max(cross, xl), xr)
        h = _distance(rx, ry, p, line) + _distance(p, line, tx, goal_y)
    return h


@ti.func
def _push(heap_f: F1, heap_i: I1, size: ti.i32, f: ti.f64, node: ti.i32):
    """Sift (f, node) up from the heap's end (ties: the older node first)."""
    at = size
    rising = 1
    while rising == 1:
        if at == 0:
            rising = 0
        else:
            up = (at - 1) // 2
            if f < heap_f[up] or (f == heap_f[up] and node < heap_i[up]):
                heap_f[at] = heap_f[up]
                heap_i[at] = heap_i[up]
                at = up
            else:
                rising = 0
    heap_f[at] = f
    heap_i[at] = node


@ti.func
def _sift_down(heap_f: F1, heap_i: I1, size: ti.i32):
    """Move the heap's last entry (at ``size``) to the top and sift it down."""
    f = heap_f[size]
    node = heap_i[size]
    at = 0
    sifting = 1
    while sifting == 1:
        child = 2 * at + 1
        if child >= size:
            sifting = 0
        else:
            right = child + 1
            if right < size and (heap_f[right] < heap_f[child]
                                 or (heap_f[right] == heap_f[child] and heap_i[right] < heap_i[child])):
                child = right
            if heap_f[child] < f or (heap_f[child] == f and heap_i[child] < node):
                heap_f[at] = heap_f[child]
                heap_i[at] = heap_i[child]
                at = child
            else:
                sifting = 0
    heap_f[at] = f
    heap_i[at] = node


@ti.func
def _queue(ints: I2, reals: F2, heap_f: F1, heap_i: I1, state: I1, bound: ti.f64, f: ti.f64, kind: ti.i32,
           rx: ti.i32, ry: ti.i32, g: ti.f64, xl: ti.f64, xr: ti.f64, line: ti.i32, d: ti.i32, run: ti.i32,
           ends: ti.i32, parent: ti.i32):
    """A node made and queued by ``f``, unless f reaches the bound; a mark is made, never queued."""
    if kind == MARK or f < bound:
        at = state[COUNT]
        state[COUNT] = at + 1
        ints[at, RX] = rx
        ints[at, RY] = ry
        ints[at, LINE] = line
        ints[at, DIR] = d
        ints[at, RUN] = run
        ints[at, KIND] = kind
        ints[at, PARENT] = parent
        ints[at, ENDS] = ends
        reals[at, G] = g
        reals[at, XL] = xl
        reals[at, XR] = xr
        if kind != MARK:
            _push(heap_f, heap_i, state[SIZE], f, at)
            state[SIZE] += 1


@ti.func
def _fresh(best: F1, stride: ti.i32, x: ti.i32, y: ti.i32, g: ti.f64) -> ti.i32:
    """Is g the least yet for the lattice point (x, y) (recorded then)? A tie is no news: either
    path's continuations are as short as the other's."""
    key = (y // 2) * stride + x // 2
    news = 0
    if g < best[key] - EPS:
        best[key] = g
        news = 1
    return news


@ti.func
def _clipped(lo_p: ti.f64, hi_p: ti.f64, lo: ti.f64, hi: ti.f64) -> ti.types.vector(2, ti.f64):
    """[lo, hi] within the portal [lo_p, hi_p], ends within EPS of the portal's taken as its ends."""
    if lo < lo_p + EPS:
        lo = lo_p
    if hi > hi_p - EPS:
        hi = hi_p
    return ti.Vector([lo, ti.max(hi, lo)])


@ti.func
def _expand_interval(offsets: I2, portals: I2, best: F1, ints: I2, reals: F2, heap_f: F1, heap_i: I1,
                     state: I1, i: ti.i32, goal_run: ti.i32, tx: ti.f64, ty: ti.f64, stride: ti.i32,
                     bound: ti.f64):
    """Interval node i: the goal, in sight or round an end, if its run holds it; else the far
    portals it sees and, round each end that is a portal's end, those beside the cone and a walk."""
    rx, ry, line, d = ints[i, RX], ints[i, RY], ints[i, LINE], ints[i, DIR]
    run, ends = ints[i, RUN], ints[i, ENDS]
    g, xl, xr = reals[i, G], reals[i, XL], reals[i, XR]
    fx, fy, ye = ti.cast(rx, ti.f64), ti.cast(ry, ti.f64), ti.cast(line, ti.f64)
    far = line + 2 * d
    ahead = ti.select(d > 0, 0, 1)   # the run's portals past it: those below when heading +y
    back = 1 - ahead                  # and those on the line it was entered by
    if run == goal_run:
        cross = fx + (tx - fx) * (ye - fy) / (ty - fy)
        if xl - EPS <= cross and cross <= xr + EPS:
            _queue(ints, reals, heap_f, heap_i, state, bound, g + _distance(fx, fy, tx, ty), GOAL, rx, ry, g,
                   0.0, 0.0, line, d, -1, 0, i)
        elif (cross < xl and ends & 1 != 0) or (cross > xr and ends & 2 != 0):
            cx = ti.select(cross < xl, xl, xr)
            g_c = g + _distance(fx, fy, cx, ye)
            _queue(ints, reals, heap_f, heap_i, state, bound, g_c + _distance(cx, ye, tx, ty), GOAL,
                   ti.cast(cx, ti.i32), line, g_c, 0.0, 0.0, line, d, -1, 0, i)
    else:
        k = (far - fy) / (ye - fy)
        cone_l = fx + (xl - fx) * k   # the cone from the root through [xl, xr], on the far line
        cone_r = fx + (xr - fx) * k
        for p in range(offsets[run, ahead], offsets[run + 1, ahead]):   # what the root sees
            lo_p = ti.cast(portals[p, 1], ti.f64)
            hi_p = ti.cast(portals[p, 2], ti.f64)
            if ti.max(lo_p, cone_l) <= ti.min(hi_p, cone_r) + EPS:
                seen = _clipped(lo_p, hi_p, ti.max(lo_p, cone_l), ti.min(hi_p, cone_r))
                f = g + _estimate(fx, fy, seen[0], seen[1], ti.cast(far, ti.f64), d, tx, ty)
                flags = ti.select(seen[0] == lo_p, 1, 0) + ti.select(seen[1] == hi_p, 2, 0)
                _queue(ints, reals, heap_f, heap_i, state, bound, f, INTERVAL, rx, ry, g, seen[0], seen[1],
                       far, d, portals[p, 0], flags, i)
        for end in range(2):   # round a portal's end: what the root cannot see
            cx = ti.select(end == 0, xl, xr)
            corner = ti.cast(cx, ti.i32)
            g_c = g + _distance(fx, fy, cx, ye)
            news = 0
            if ends & (1 << end) != 0:   # (Taichi's "and" evaluates both sides)
                news = _fresh(best, stride, corner, line, g_c)
            if news == 1:
                mark = state[COUNT]
                _queue(ints, reals, heap_f, heap_i, state, bound, 0.0, MARK, corner, line, g_c, 0.0, 0.0,
                       line, d, run, 0, i)
                cone = ti.select(end == 0, cone_l, cone_r)
                for p in range(offsets[run, ahead], offsets[run + 1, ahead]):   # beside the cone
                    lo_p = ti.cast(portals[p, 1], ti.f64)
                    hi_p = ti.cast(portals[p, 2], ti.f64)
                    if (end == 0 and lo_p < cone - EPS) or (end == 1 and hi_p > cone + EPS):
                        lo = ti.select(end == 0, lo_p, ti.max(lo_p, cone))
                        hi = ti.select(end == 0, ti.min(hi_p, cone), hi_p)
                        f = g_c + _estimate(cx, ye, lo, hi, ti.cast(far, ti.f64), d, tx, ty)
                        flags = ti.select(lo == lo_p, 1, 0) + ti.select(hi == hi_p, 2, 0)
                        _queue(ints, reals, heap_f, heap_i, state, bound, f, INTERVAL, corner, line, g_c, lo,
                               hi, far, d, portals[p, 0], flags, mark)
                for p in range(offsets[run, back], offsets[run + 1, back]):   # a walk on along the line,
                    x = ti.select(end == 0, portals[p, 2], portals[p, 1])    # past the entry portal
                    if (end == 0 and x < corner) or (end == 1 and x > corner):
                        g_w = g_c + ti.abs(ti.cast(x - corner, ti.f64))
                        if _fresh(best, stride, x, line, g_w) == 1:
                            f = g_w + _distance(ti.cast(x, ti.f64), ye, tx, ty)
                            _queue(ints, reals, heap_f, heap_i, state, bound, f, WALK_LEFT + end, x, line,
                                   g_w, 0.0, 0.0, line, -d, portals[p, 0], 0, mark)


@ti.func
def _see_all(offsets: I2, portals: I2, ints: I2, reals: F2, heap_f: F1, heap_i: I1, state: I1, i: ti.i32,
             side: ti.i32, edge: ti.i32, tx: ti.f64, ty: ti.f64, bound: ti.f64):
    """Every portal of node i's run on ``side`` (0: below, 1: above), on the line ``edge``, in sight
    of its root (on that run's boundary or inside it): an interval node each, both ends corners."""
    rx, ry, run, g = ints[i, RX], ints[i, RY], ints[i, RUN], reals[i, G]
    d = 1 - 2 * side
    for p in range(offsets[run, side], offsets[run + 1, side]):
        lo = ti.cast(portals[p, 1], ti.f64)
        hi = ti.cast(portals[p, 2], ti.f64)
        f = g + _estimate(ti.cast(rx, ti.f64), ti.cast(ry, ti.f64), lo, hi, ti.cast(edge, ti.f64), d, tx,
                          ty)
        _queue(ints, reals, heap_f, heap_i, state, bound, f, INTERVAL, rx, ry, g, lo, hi, edge, d,
               portals[p, 0], 3, i)


@ti.func
def _expand_walk(offsets: I2, portals: I2, best: F1, ints: I2, reals: F2, heap_f: F1, heap_i: I1, state: I1,
                 i: ti.i32, goal_run: ti.i32, tx: ti.f64, ty: ti.f64, stride: ti.i32, bound: ti.f64):
    """Walk node i (its root on the line, at the end of the portal into its run): the goal, or the
    run's far portals and the walk on. The start (``LINE``: its run's top): its portals, above first."""
    rx, ry, line, d = ints[i, RX], ints[i, RY], ints[i, LINE], ints[i, DIR]
    run, kind = ints[i, RUN], ints[i, KIND]
    g = reals[i, G]
    fx, fy = ti.cast(rx, ti.f64), ti.cast(ry, ti.f64)
    ahead = ti.select(d > 0, 0, 1)
    if kind == START:   # (the host answers a goal in the start's own run)
        _see_all(offsets, portals, ints, reals, heap_f, heap_i, state, i, 1, line, tx, ty, bound)
        _see_all(offsets, portals, ints, reals, heap_f, heap_i, state, i, 0, line + 2, tx, ty, bound)
    elif run == goal_run:
        _queue(ints, reals, heap_f, heap_i, state, bound, g + _distance(fx, fy, tx, ty), GOAL, rx, ry, g, 0.0,
               0.0, line, d, -1, 0, i)
    else:
        _see_all(offsets, portals, ints, reals, heap_f, heap_i, state, i, ahead, line + 2 * d, tx, ty, bound)
        left = ti.select(kind == WALK_LEFT, 1, 0)
        for p in range(offsets[run, 1 - ahead], offsets[run + 1, 1 - ahead]):
            x = ti.select(left == 1, portals[p, 2], portals[p, 1])
            if (left == 1 and x < rx) or (left == 0 and x > rx):
                g_w = g + ti.abs(ti.cast(x - rx, ti.f64))
                if _fresh(best, stride, x, line, g_w) == 1:
                    f = g_w + _distance(ti.cast(x, ti.f64), fy, tx, ty)
                    _queue(ints, reals, heap_f, heap_i, state, bound, f, kind, x, line, g_w, 0.0, 0.0, line,
                           -d, portals[p, 0], 0, i)


@ti.kernel
def _kernel_search(offsets: I2, portals: I2, best: F1, ints: I2, reals: F2, heap_f: F1, heap_i: I1, state: I1,
                   goal_run: ti.i32, tx: ti.f64, ty: ti.f64, stride: ti.i32, bound: ti.f64, budget: ti.i32,
                   reserve: ti.i32):
    ti.loop_config(serialize=True)
    for _ in range(1):
        status = RUNNING
        steps = 0
        while status == RUNNING:
            if state[SIZE] == 0:
                status = EXHAUSTED
            elif state[COUNT] + reserve > ints.shape[0]:
                status = GROW
            elif steps >= budget:
                status = PAUSED
            else:
                i = heap_i[0]
                state[SIZE] -= 1
                if state[SIZE] > 0:
                    _sift_down(heap_f, heap_i, state[SIZE])
                kind, rx, ry = ints[i, KIND], ints[i, RX], ints[i, RY]
                if kind == GOAL:
                    status = FOUND
                    state[FINAL] = i
                elif rx % 2 == 1 or reals[i, G] <= best[(ry // 2) * stride + rx // 2] + EPS:   # else its root
                    if kind != START:                                                        # was reached
                        steps += 1                                                           # shorter since
                        state[EXPANDED] += 1
                    if kind == INTERVAL:
                        _expand_interval(offsets, portals, best, ints, reals, heap_f, heap_i, state, i,
                                         goal_run, tx, ty, stride, bound)
                    else:
                        _expand_walk(offsets, portals, best, ints, reals, heap_f, heap_i, state, i, goal_run,
                                     tx, ty, stride, bound)
        state[STATUS] = status


def search_slice(offsets, portals, best, ints, reals, heap_f, heap_i, state, goal_run: int, goal, stride: int,
                 bound: float, budget: int, reserve: int) -> int:
    """Run the search of ``state`` for at most ``budget`` more expansions; returns its status
    (FOUND: ``state[FINAL]`` is the goal's node, EXHAUSTED, GROW: the pool needs more room, PAUSED)."""
    _kernel_search(offsets, portals, best, ints, reals, heap_f, heap_i, state, int(goal_run), float(goal[0]),
                   float(goal[1]), int(stride), float(bound), int(budget), int(reserve))
    return int(state[STATUS])
