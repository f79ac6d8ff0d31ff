"""Every kernel on one backend, on fixed inputs, saved for comparison with another backend.

    python benchmarks/parity.py --arch vulkan OUT.npz

Runs, on inputs made from fixed seeds: line of sight for every pair of a population (with and
without the clearance skip) and for a batch of segments; the exact planner's lattice sight and one
expansion; the compiled grid A* (8- and 16-connected); and a whole plan of the fused planner, seed 0,
on a paper map. ``tests/test_vulkan.py`` and ``benchmarks/gpu_check.py`` compare two such files.
Prints one line: the backend it ran on.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def inputs():
    import cv2

    rng = np.random.default_rng(11)
    free = np.ones((160, 200), dtype=bool)
    for _ in range(25):
        x, y = rng.integers(0, 190), rng.integers(0, 150)
        free[y:y + rng.integers(3, 20), x:x + rng.integers(3, 20)] = False
    points = rng.uniform(0.5, 159.5, size=(40, 9, 2)).astype(np.float32)
    points[..., 0] *= 200 / 160
    a = rng.uniform(0.5, 159.5, size=(500, 2)).astype(np.float32)
    b = rng.uniform(0.5, 159.5, size=(500, 2)).astype(np.float32)
    maze = cv2.imread(str(ROOT / "maps" / "one_obstacle.png"), cv2.IMREAD_GRAYSCALE) >= 128
    return free, points, a, b, maze


def run(arch: str) -> dict:
    import mnhs_taichi

    running = mnhs_taichi.init(arch)   # before the kernels' import, which imports Taichi
    from kernels import los
    from mnhs_taichi import PlannerConfig, plan
    from mnhs_taichi.exact.corners import CornerGraph, shortest_path
    from mnhs_taichi.maps.grid import clearance
    from mnhs_taichi.search.mnhs import mnhs_grid

    free, points, a, b, paper = inputs()
    field = clearance(free)
    out = {"backend": np.array(running)}
    out["pairs"] = los.pair_visibility(free, points)
    out["pairs_skip"] = los.pair_visibility(free, points, clearance=field)
    out["segments"] = los.segments_free(free, a, b)
    out["segments_skip"] = los.segments_free(free, a, b, clearance=field)
    graph = CornerGraph(free)
    # The corner search's kernels on every backend (on the CPU the interval search would answer).
    ends = np.array([1.5, 1.5]), np.array([198.5, 158.5])
    vertices, length, expanded = shortest_path(free, *ends, graph=graph, corners=True)
    out["exact_path"], out["exact_length"], out["exact_expanded"] = np.asarray(vertices), np.array(length), np.array(expanded)
    for connectivity in (8, 16):   # the compiled search where the backend runs it (the CPU), else the host's loop
        found = mnhs_grid(free, (1, 1), (198, 158), alpha=1, connectivity=connectivity, record=True, core="auto")
        out[f"astar{connectivity}_path"], out[f"astar{connectivity}_order"] = found.path, found.order
        out[f"astar{connectivity}_cost"] = np.array(found.cost)
    # The grid path pulled taut in one serial launch (the warm re-planner's repair).
    out["chain"] = los.farthest_chain(free, out["astar8_path"] + 0.5, clearance=field)
    result = plan(paper, config=PlannerConfig(generations=15, population=40), seed=0)
    out["plan_path"], out["plan_best"] = result.path, np.array([r.best for r in result.history])
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "vulkan", "gpu"))
    parser.add_argument("out", type=Path)
    args = parser.parse_args(argv)
    results = run(args.arch)
    np.savez(args.out, **results)
    print(f"parity: ran on {results['backend']}")
    return 0


def compare(one: dict, two: dict, tolerance: float = 1e-3) -> list[str]:
    """The differences between two runs, one line each (empty: the backends agree). Integer and
    boolean results must be equal; float32 lengths equal to ``tolerance`` px where both are finite,
    and infinite in the same places; the planner's path and history bit for bit."""
    problems = []
    for key in sorted(set(one) - {"backend"}):
        x, y = np.asarray(one[key]), np.asarray(two[key])
        if x.shape != y.shape:
            problems.append(f"{key}: shapes {x.shape} and {y.shape}")
        elif key in ("pairs", "pairs_skip"):
            finite = np.isfinite(x)
            if not np.array_equal(finite, np.isfinite(y)):
                problems.append(f"{key}: {int((finite != np.isfinite(y)).sum())} pairs free on one backend only")
            elif finite.any() and np.abs(x[finite] - y[finite]).max() > tolerance:
                problems.append(f"{key}: lengths differ by {np.abs(x[finite] - y[finite]).max():.3g} px")
        elif not np.array_equal(x, y):
            problems.append(f"{key}: differs")
    return problems


if __name__ == "__main__":
    sys.exit(main())
