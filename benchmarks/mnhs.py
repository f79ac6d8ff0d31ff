"""Grid MNHS benchmark on Moving AI 512 x 512 scenarios, side by side with a minimal heapq A*: the
compiled A* kernel (``kernels/gridsearch.py``) and the Python A* loop it is the twin of, MNHS with
two and three neurons compiled (``kernels/bands.py``) and in the general core it is the twin of,
and the same A* in plain C as the kernel's ceiling, all in one run.

    python benchmarks/mnhs.py [--per-map 12] [--no-c]

For each map, the longest ``--per-map`` scenarios (8-connected, no corner cutting). Prints time,
expansions per second, each compiled search's rate against its Python twin's, nodes expanded per
alpha (the price of the paper's "backup paths"), and checks every cost against the published
optimum. The C reference (``benchmarks/reference/astar.c``) is built with the system's ``cc -O2``;
without a C compiler (or with ``--no-c``) its row is left out.
"""

import argparse
import ctypes
import heapq
import math
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np

from mnhs_taichi.maps.movingai import read_scenarios, tolerance

MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"
from mnhs_taichi.maps import load_map
from mnhs_taichi.search.mnhs import mnhs_grid

MAPS = ["maze512-1-0", "maze512-4-0", "random512-10-0", "random512-25-0", "8room_000", "32room_000"]
SQRT2 = math.sqrt(2.0)


def heapq_astar(free: np.ndarray, start, goal) -> tuple[float, int]:
    """The textbook baseline: heapq open list, dict g, set closed, octile moves, Euclidean h."""
    height, width = free.shape
    stride = width + 2
    cells = bytes(np.pad(free, 1).astype(np.uint8).ravel())
    source = (start[1] + 1) * stride + start[0] + 1
    target = (goal[1] + 1) * stride + goal[0] + 1
    gx, gy = goal[0] + 1, goal[1] + 1
    moves = [(1, 1.0, 0, 0), (-1, 1.0, 0, 0), (stride, 1.0, 0, 0), (-stride, 1.0, 0, 0),
             (stride + 1, SQRT2, 1, stride), (stride - 1, SQRT2, -1, stride),
             (-stride + 1, SQRT2, 1, -stride), (-stride - 1, SQRT2, -1, -stride)]
    g = {source: 0.0}
    closed = set()
    heap = [(0.0, source)]
    expanded = 0
    while heap:
        _, node = heapq.heappop(heap)
        if node in closed:
            continue
        if node == target:
            return g[node], expanded
        closed.add(node)
        expanded += 1
        g_node = g[node]
        for offset, cost, ox, oy in moves:
            nb = node + offset
            if cells[nb] and (not ox or (cells[node + ox] and cells[node + oy])):
                g_new = g_node + cost
                if g_new < g.get(nb, math.inf):
                    g[nb] = g_new
                    heapq.heappush(heap, (g_new + math.hypot(nb % stride - gx, nb // stride - gy), nb))
    return math.inf, expanded


def c_reference(directory: str):
    """The C A* as ``(free, start, goal) -> (cost, expanded)``, or None without a C compiler."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    library = Path(directory) / "astar.so"
    source = ROOT / "benchmarks" / "reference" / "astar.c"
    subprocess.run([compiler, "-O2", "-shared", "-fPIC", "-o", str(library), str(source), "-lm"], check=True)
    search = ctypes.CDLL(str(library)).grid_astar
    search.restype = ctypes.c_long

    def run(free: np.ndarray, start, goal) -> tuple[float, int]:
        stride = free.shape[1] + 2
        cells = np.pad(free, 1).astype(np.uint8).ravel()
        size = len(cells)
        g, parent, closed = np.empty(size), np.empty(size, np.int32), np.empty(size, np.uint8)
        cost, capacity = ctypes.c_double(), 2 * size
        ends = ((start[1] + 1) * stride + start[0] + 1, (goal[1] + 1) * stride + goal[0] + 1)
        while True:
            heap = np.empty(3 * capacity)   # 24-byte entries
            scratch = (a.ctypes.data_as(ctypes.c_void_p) for a in (g, parent, closed, heap))
            expanded = search(cells.ctypes.data_as(ctypes.c_void_p), size, stride, *ends, ctypes.byref(cost),
                              *scratch, ctypes.c_long(capacity))
            if expanded >= 0:
                return cost.value, expanded
            capacity *= 2
    return run


# (label, alpha, core, the label of the Python twin whose rate it is compared with)
PLANNERS = (("A* compiled (kernel)", 1, "compiled", "A* Python loop"), ("A* Python loop", 1, "python", None),
            ("MNHS alpha=2 compiled (kernel)", 2, "compiled", "MNHS alpha=2 general core"),
            ("MNHS alpha=2 general core", 2, "general", None),
            ("MNHS alpha=3 compiled (kernel)", 3, "compiled", "MNHS alpha=3 general core"),
            ("MNHS alpha=3 general core", 3, "general", None))


def main() -> None:
    import mnhs_taichi

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-map", type=int, default=12)
    parser.add_argument("--no-c", action="store_true", help="leave out the C reference")
    args = parser.parse_args()
    mnhs_taichi.init("cpu")
    warm = load_map(MOVINGAI / "maze512-1-0.map").free
    for alpha in (1, 2):   # each kernel compiles once
        mnhs_grid(warm, *np.argwhere(warm)[[0, -1]][:, ::-1].tolist(), alpha=alpha, core="compiled")
    build = tempfile.TemporaryDirectory()
    in_c = None if args.no_c else c_reference(build.name)
    print(f"# grid MNHS vs heapq A* ({args.per_map} longest scenarios per map)\n")
    if in_c is None:
        print("(no C reference: " + ("--no-c" if args.no_c else "no C compiler") + ")\n")
    print("| map | planner | time s | expanded | expansions / s | rate vs its Python twin | time vs heapq A* "
          "| costs = published |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    totals: dict[str, list[float]] = {}
    for name in MAPS:
        free = load_map(MOVINGAI / f"{name}.map").free
        scenarios = read_scenarios(MOVINGAI / f"{name}.map.scen")
        problems = sorted(scenarios, key=lambda p: p.optimal)[-args.per_map:]
        rows = {}
        t0 = time.perf_counter()
        expanded = sum(heapq_astar(free, p.start, p.goal)[1] for p in problems)
        rows["heapq A*"] = (time.perf_counter() - t0, expanded, True)
        if in_c is not None:
            t0 = time.perf_counter()
            results = [in_c(free, p.start, p.goal) for p in problems]
            elapsed = time.perf_counter() - t0
            exact = all(abs(c - p.optimal) <= tolerance(p.optimal) for (c, _), p in zip(results, problems))
            rows["A* in C (cc -O2, reference)"] = (elapsed, sum(e for _, e in results), exact)
        for label, alpha, core, _ in PLANNERS:
            t0 = time.perf_counter()
            results = [mnhs_grid(free, p.start, p.goal, alpha=alpha, core=core) for p in problems]
            elapsed = time.perf_counter() - t0
            exact = all(abs(r.cost - p.optimal) <= tolerance(p.optimal) for r, p in zip(results, problems))
            rows[label] = (elapsed, sum(r.expanded for r in results), exact)
        for planner, (elapsed, expanded, exact) in rows.items():
            totals.setdefault(planner, [0.0, 0])
            totals[planner][0] += elapsed
            totals[planner][1] += expanded
        print_rows(name, {planner: (elapsed, expanded, "yes" if exact else "NO")
                          for planner, (elapsed, expanded, exact) in rows.items()})
    print_rows("**all**", {planner: (*total, "") for planner, total in totals.items()})
    build.cleanup()


def print_rows(name: str, rows: dict) -> None:
    """One map's rows: each compiled search's rate against its Python twin's (the C one against the
    Python A* loop's), every time against the heapq A*'s."""
    twins = {label: twin for label, _, _, twin in PLANNERS}
    twins["A* in C (cc -O2, reference)"] = "A* Python loop"
    base = rows["heapq A*"][0]
    for planner, (elapsed, expanded, exact) in rows.items():
        twin = twins.get(planner)
        ratio = ""
        if twin is not None:
            ratio = f"{(expanded / elapsed) / (rows[twin][1] / rows[twin][0]):.1f}x"
        print(f"| {name} | {planner} | {elapsed:.2f} | {expanded:,} | {expanded / elapsed:,.0f} | {ratio} | "
              f"{elapsed / base:.2f} | {exact} |")


if __name__ == "__main__":
    main()
