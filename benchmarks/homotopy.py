"""How often the fused planner's seed path and its final path are in the optimal homotopy class,
on the room and random maps of ``exact_optima.json``.

    python benchmarks/homotopy.py [--maps 8room_000 ...] [--every K] [--seed 0]

For every row (or every K-th): the exact planner's path, the coarse-grid seed path the EA starts
from (``seeding.seed_path``), and the default planner's reported path. Each is compared with the
exact path by ``mnhs_taichi.geometry.homotopy.same_class`` (the loop they make winds around no obstacle). A
final path within 1e-6 of the optimum counts as optimal even in another class (a tie). Prints a
markdown table and a summary.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from mnhs_taichi import PlannerConfig, plan
from mnhs_taichi.geometry.homotopy import obstacle_points, same_class
from mnhs_taichi.maps import load_map

ROOT = Path(__file__).resolve().parents[1]
OPTIMA = ROOT.parent / "shared" / "benchmarks" / "movingai" / "exact_optima.json"
MAPS = ("32room_000", "8room_000", "random512-10-0", "random512-25-0")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--maps", nargs="*", default=list(MAPS))
    parser.add_argument("--every", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--optima", type=Path, default=OPTIMA)
    args = parser.parse_args(argv)
    if not args.optima.exists():
        print(f"homotopy.py: error: {args.optima} not found", file=sys.stderr)
        return 2
    wanted = {name.removesuffix(".map") for name in args.maps}
    rows = [r for r in json.loads(args.optima.read_text()) if r["map"].removesuffix(".map") in wanted]
    rows = rows[::max(1, args.every)]

    import mnhs_taichi
    from mnhs_taichi.engine.seeding import seed_path
    from mnhs_taichi.sight import TaichiSight

    mnhs_taichi.init(arch="cpu")
    maps, points, sights, lines, tally = {}, {}, {}, [], {}
    for row in rows:
        name = row["map"]
        if name not in maps:
            maps[name] = load_map(args.optima.parent / name)
            points[name] = obstacle_points(maps[name].free)
            sights[name] = TaichiSight(maps[name].free)
        m, s, g = maps[name], tuple(row["start"]), tuple(row["goal"])
        exact = plan(m, s, g, PlannerConfig(planner="exact")).path
        seeded = seed_path(sights[name], np.asarray(s, float) + 0.5, np.asarray(g, float) + 0.5)
        t0 = time.perf_counter()
        result = plan(m, s, g, PlannerConfig(), seed=args.seed)
        seconds = time.perf_counter() - t0
        ratio = result.length / row["exact"]
        seed_ok = seeded is not None and same_class(seeded.points, exact, m.free, points[name])
        final_class = same_class(result.path, exact, m.free, points[name])
        final_ok = final_class or ratio <= 1 + 1e-6
        fallback = math.isnan(result.ea_length)
        key = name.removesuffix(".map")
        t = tally.setdefault(key, [0, 0, 0, 0, [], []])
        t[0] += 1
        t[1] += seed_ok
        t[2] += final_ok
        t[3] += fallback
        (t[4] if final_ok else t[5]).append(ratio)
        lines.append(f"| {key} | {row['scen_index']} | {row['exact']:.3f} | {'yes' if seed_ok else 'no'} | "
                     f"{'yes' if final_class else 'tie' if final_ok else 'no'} | {ratio:.6f} | "
                     f"{'yes' if fallback else 'no'} | {seconds:.2f} |")
        print(lines[-1], flush=True)
    print("\n| map | scen | exact px | seed in the optimal class | final in it | final / exact | fallback | s |")
    print("|---|---:|---:|---|---|---:|---|---:|")
    print("\n".join(lines))
    print(f"\n{len(rows)} problems, seed {args.seed}:")
    for key, (n, seed_ok, final_ok, fallback, inside, outside) in tally.items():
        def mean(values):
            return f"{sum(values) / len(values):.6f}" if values else "-"

        print(f"- {key}: seed path in the optimal class {seed_ok}/{n}, final path {final_ok}/{n} "
              f"(fallback {fallback}); final / exact mean {mean(inside)} in the class, {mean(outside)} outside")
    return 0


if __name__ == "__main__":
    sys.exit(main())
