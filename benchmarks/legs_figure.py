"""The figure of the leg-wise EA for the README: two generations in a row on a Moving AI maze.

    python benchmarks/legs_figure.py [--out benchmarks/results/legs.png]

Each panel shows the best route of one generation, its legs in alternating colours with the free
edges MNHS searched on each leg's graph, and the anchors (white dots) where the legs meet; between
the panels the cuts have moved by ``legs.SHIFT`` waypoints. Needs matplotlib (the ``bench`` extra).
"""

import argparse
import json
import sys
from itertools import pairwise
from pathlib import Path

import numpy as np

from mnhs_taichi import PlannerConfig, load_map
from mnhs_taichi.engine.legs import leg_cuts
from mnhs_taichi.engine.planner import Planner

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "movingai"
OUT = ROOT / "benchmarks" / "results" / "legs.png"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--generation", type=int, default=6, help="the first of the two generations shown")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import mnhs_taichi

    mnhs_taichi.init("cpu")
    grid_map = load_map(DATA / "maze512-4-0.map")
    row = next(r for r in json.loads((DATA / "exact_optima.json").read_text())
               if r["map"] == "maze512-4-0.map" and r["scen_index"] == 195)
    planner = Planner(grid_map, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(refine=False), rng=0)
    snaps = [planner.step() for _ in range(args.generation + 2)][-2:]
    route = snaps[0].best_path
    lo, hi = route.min(axis=0) - 8, route.max(axis=0) + 8
    fig, axes = plt.subplots(1, 2, figsize=(12, 6.4))
    colours = ("#e8a33c", "#3c8de8")
    for ax, snap, generation in zip(axes, snaps, (args.generation, args.generation + 1)):
        ax.imshow(grid_map.free, cmap="gray", vmin=-0.6, vmax=1.0, interpolation="nearest")
        points = np.concatenate([[planner.source], snap.best_waypoints, [planner.target]])
        cuts = leg_cuts(planner.beta, generation)
        for leg, (a, b) in enumerate(pairwise(cuts)):
            own = points[a:b + 1]
            ax.plot(*own.T, ".", color=colours[leg % 2], markersize=3)
        edges = snap.best_edges
        for edge in edges:
            ax.plot(*edge.T, "-", color="#9a9a9a", linewidth=0.3, alpha=0.5)
        ax.plot(*snap.best_path.T, "-", color="#d62728", linewidth=1.4)
        ax.plot(*points[cuts].T, "o", color="white", markeredgecolor="black", markersize=5)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(hi[1], lo[1])
        ax.set_title(f"generation {generation}: {len(cuts) - 1} legs, route {snap.record.best:.1f} px")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"maze512-4-0, scenario {row['scen_index']}: beta = {planner.beta} waypoints in legs of 8 "
                 "(white: anchors; grey: free edges of each leg's graph; red: the best route)")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
