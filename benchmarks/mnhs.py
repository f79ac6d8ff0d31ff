"""Grid MNHS benchmark on Moving AI 512 x 512 scenarios, side by side with a minimal heapq A*: the
compiled A* kernel (``kernels/gridsearch.py``), the Python A* loop it is the twin of, and MNHS with
two and three neurons (the general core), all in one run.

    python benchmarks/mnhs.py [--per-map 12]

For each map, the longest ``--per-map`` scenarios (8-connected, no corner cutting). Prints time,
expansions per second and nodes expanded per alpha (the price of the paper's "backup paths"), and
checks every cost against the published optimum.
"""

import argparse
import heapq
import math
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


def main() -> None:
    import mnhs_taichi

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-map", type=int, default=12)
    args = parser.parse_args()
    mnhs_taichi.init("cpu")
    warm = load_map(MOVINGAI / "maze512-1-0.map").free
    mnhs_grid(warm, *np.argwhere(warm)[[0, -1]][:, ::-1].tolist(), alpha=1, core="compiled")   # compiles once
    print(f"# grid MNHS vs heapq A* ({args.per_map} longest scenarios per map)\n")
    print("| map | planner | time s | expanded | expansions / s | time vs heapq A* | costs = published |")
    print("|---|---|---:|---:|---:|---:|---|")
    totals: dict[str, list[float]] = {}
    for name in MAPS:
        free = load_map(MOVINGAI / f"{name}.map").free
        problems = sorted(read_scenarios(MOVINGAI / f"{name}.map.scen"), key=lambda p: p.optimal)[-args.per_map:]
        rows = {}
        t0 = time.perf_counter()
        expanded = sum(heapq_astar(free, p.start, p.goal)[1] for p in problems)
        rows["heapq A*"] = (time.perf_counter() - t0, expanded, True)
        for label, alpha, core in (("A* compiled (kernel)", 1, "compiled"), ("A* Python loop", 1, "python"),
                                   ("MNHS alpha=2", 2, "general"), ("MNHS alpha=3", 3, "general")):
            t0 = time.perf_counter()
            results = [mnhs_grid(free, p.start, p.goal, alpha=alpha, core=core) for p in problems]
            elapsed = time.perf_counter() - t0
            exact = all(abs(r.cost - p.optimal) <= tolerance(p.optimal) for r, p in zip(results, problems))
            rows[label] = (elapsed, sum(r.expanded for r in results), exact)
        base = rows["heapq A*"][0]
        for planner, (elapsed, expanded, exact) in rows.items():
            totals.setdefault(planner, [0.0, 0])
            totals[planner][0] += elapsed
            totals[planner][1] += expanded
            print(f"| {name} | {planner} | {elapsed:.2f} | {expanded:,} | {expanded / elapsed:,.0f} | "
                  f"{elapsed / base:.2f} | {'yes' if exact else 'NO'} |")
    base = totals["heapq A*"][0]
    for planner, (elapsed, expanded) in totals.items():
        print(f"| **all** | {planner} | {elapsed:.2f} | {expanded:,} | {expanded / elapsed:,.0f} | {elapsed / base:.2f} | |")


if __name__ == "__main__":
    main()
