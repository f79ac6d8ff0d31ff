"""Would islands of class-distinct seed routes put the EA in the optimal homotopy class? An experiment
on the 80 rows of ``exact_optima.json``, before building an islands EA.

    python benchmarks/islands.py [--maps 8room_000 ...] [--islands 4]

For every row: the coarse-grid seed route the EA starts from (``seeding.seed_path``), and up to
``--islands`` - 1 alternatives in other homotopy classes, each the seed search run again with one
stretch of the seed route closed (the route cut into equal stretches; ``CORRIDOR`` coarse cells round
the stretch closed, ``KEEP`` round start and goal kept open), so it must pass that stretch's obstacles
another way: the k next-shortest local detours. Each route is then pulled taut (``refine.refine``, the
refinement the reported path gets). The table says whether the seed and any alternative are in the
optimal class (``geometry.homotopy.same_class`` against the exact path), the taut lengths over the
optimum, and the seconds the alternatives took. An islands EA can only help where an alternative is in
the optimal class, or its taut length beats the seed's. Writes ``benchmarks/results/islands.md``.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OPTIMA = ROOT.parent / "shared" / "benchmarks" / "movingai" / "exact_optima.json"
RESULTS = ROOT / "benchmarks" / "results" / "islands.md"
CORRIDOR, KEEP = 1, 2


def class_routes(sight, first, count: int, obstacles) -> list:
    """``first`` and up to ``count - 1`` local detours of it, pairwise in different classes."""
    from mnhs_taichi.engine.seeding import attach, coarse_route
    from mnhs_taichi.maps.grid import coarse_grid
    from mnhs_taichi.geometry.homotopy import same_class

    start, goal = first.points[0], first.points[-1]
    coarse = coarse_grid(sight.free, first.factor)
    ends = [attach(sight, coarse, first.factor, p) for p in (start, goal)]
    keep = np.zeros(coarse.shape, dtype=np.uint8)
    for x, y in ends:
        keep[y, x] = 1
    keep = cv2.dilate(keep, np.ones((2 * KEEP + 1,) * 2, np.uint8)).astype(bool)
    routes = [first]
    for stretch in np.array_split(first.cells, count - 1):
        closed = np.zeros(coarse.shape, dtype=np.uint8)
        closed[stretch[:, 1], stretch[:, 0]] = 1
        closed = cv2.dilate(closed, np.ones((2 * CORRIDOR + 1,) * 2, np.uint8)).astype(bool)
        found = coarse_route(sight, coarse & ~(closed & ~keep), first.factor, start, goal, ends)
        if found is not None and not any(same_class(found.points, r.points, sight.free, obstacles) for r in routes):
            routes.append(found)
    return routes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--maps", nargs="*", default=None)
    parser.add_argument("--islands", type=int, default=4)
    parser.add_argument("--optima", type=Path, default=OPTIMA)
    args = parser.parse_args(argv)
    if not args.optima.exists():
        print(f"islands.py: error: {args.optima} not found", file=sys.stderr)
        return 2
    if args.islands < 2:
        print("islands.py: error: --islands must be at least 2", file=sys.stderr)
        return 2
    import mnhs_taichi
    from mnhs_taichi import PlannerConfig, plan
    from mnhs_taichi.engine.refine import refine
    from mnhs_taichi.engine.seeding import seed_path
    from mnhs_taichi.geometry import path_length, validate_path
    from mnhs_taichi.geometry.homotopy import obstacle_points, same_class
    from mnhs_taichi.maps import load_map
    from mnhs_taichi.output.files import write_atomic
    from mnhs_taichi.sight import TaichiSight

    mnhs_taichi.init(arch="cpu")
    rows = json.loads(args.optima.read_text())
    if args.maps:
        wanted = {name.removesuffix(".map") for name in args.maps}
        rows = [r for r in rows if r["map"].removesuffix(".map") in wanted]
    maps, lines, tally = {}, [], {}
    for row in rows:
        name = row["map"]
        if name not in maps:
            m = load_map(args.optima.parent / name)
            maps[name] = (m, TaichiSight(m.free), obstacle_points(m.free))
        m, sight, obstacles = maps[name]
        exact = plan(m, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(planner="exact")).path
        first = seed_path(sight, np.asarray(row["start"], float) + 0.5, np.asarray(row["goal"], float) + 0.5)
        t0 = time.perf_counter()
        routes = class_routes(sight, first, args.islands, obstacles)
        seconds = time.perf_counter() - t0
        in_class = [same_class(r.points, exact, m.free, obstacles) for r in routes]
        taut = [path_length(refine(sight, r.points, accept=lambda p: validate_path(m.free, p))) / row["exact"]
                for r in routes]
        best_other = min(taut[1:], default=float("inf"))
        key = name.removesuffix(".map")
        t = tally.setdefault(key, [0, 0, 0, 0, 0, []])
        t[0] += 1
        t[1] += in_class[0]
        t[2] += any(in_class[1:]) and not in_class[0]
        t[3] += best_other < taut[0] * (1 - 1e-9)
        t[4] += len(routes) - 1
        t[5].append(seconds)
        lines.append(f"| {key} | {row['scen_index']} | {'yes' if in_class[0] else 'no'} | {len(routes) - 1} | "
                     f"{'yes' if any(in_class[1:]) else 'no'} | {taut[0]:.5f} | "
                     f"{best_other:.5f} | {seconds:.3f} |")
        print(lines[-1], flush=True)
    head = ["| map | scen | seed in the optimal class | alternatives | one in it | seed taut / exact | "
            "best alternative taut / exact | alternatives s |", "|---|---:|---|---:|---|---:|---:|---:|"]
    summary = [f"{len(rows)} rows, up to {args.islands - 1} alternatives each:"]
    for key, (n, seed_ok, rescued, shorter, found, seconds) in tally.items():
        summary.append(f"- {key}: seed in the optimal class {seed_ok}/{n}; an alternative in it where the seed "
                       f"is not: {rescued}/{n - seed_ok}; an alternative shorter than the seed once both are taut: "
                       f"{shorter}/{n}; {found} alternatives; {min(seconds):.3f}-{max(seconds):.3f} s a row")
    text = "\n".join(summary) + "\n\n" + "\n".join(head + lines) + "\n"
    print(text)
    if not args.maps:
        write_atomic(RESULTS, f"`python benchmarks/islands.py {' '.join(argv or sys.argv[1:])}`\n\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
