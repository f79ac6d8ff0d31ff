"""The figure of the exact polish for docs/how-it-works.md: one Moving AI problem where the seed's
homotopy class is not the optimum's.

    python benchmarks/polish_figure.py [--map random512-25-0 --scen 1104] [--out benchmarks/results/polish.png]

Left, the whole problem: the refined path (blue, in the seed's class) and the polished one (red).
Right, a close-up where they part: the 32 px band the exact planner searched (light), the obstacles
(black) and both paths. The title gives both lengths against the exact optimum of
``exact_optima.json``. Needs matplotlib (the ``bench`` extra).
"""

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from mnhs_taichi import PlannerConfig, Problem, load_map, plan
from mnhs_taichi.exact.polish import band_polish
from mnhs_taichi.geometry import path_length

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "movingai"
OUT = ROOT / "benchmarks" / "results" / "polish.png"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--map", default="random512-25-0")
    parser.add_argument("--scen", type=int, default=1104)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import mnhs_taichi

    mnhs_taichi.init("cpu")
    row = next((r for r in json.loads((DATA / "exact_optima.json").read_text())
                if r["map"] == f"{args.map}.map" and r["scen_index"] == args.scen), None)
    if row is None:
        print(f"polish_figure.py: error: no row {args.map} {args.scen} in exact_optima.json", file=sys.stderr)
        return 2
    grid_map = load_map(DATA / row["map"])
    width = PlannerConfig().polish
    refined = plan(grid_map, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(polish=0.0)).path
    problem = Problem.build(grid_map, 0.0, tuple(row["start"]), tuple(row["goal"]))
    polished = band_polish(problem, refined, problem.accepts, width)
    band = np.zeros(grid_map.free.shape, np.uint8)
    cv2.polylines(band, [np.round(refined * 16 - 8).astype(np.int32)], False, 1, thickness=2 * int(width) + 1, shift=4)

    apart = np.hypot(*(polished[:, None] - refined[None]).transpose(2, 0, 1)).min(axis=1)
    centre = polished[np.argmax(apart)]
    image = np.where(grid_map.free, 1.0, 0.0)
    shade = np.where(band > 0, 0.85, 1.0) * image
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.4))
    for ax, zoom in zip(axes, (False, True)):
        ax.imshow(shade, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        ax.plot(*refined.T, color="tab:blue", lw=1.6 if zoom else 1.0, label="refined (the seed's class)")
        ax.plot(*polished.T, color="tab:red", lw=1.6 if zoom else 1.0, label="polished (exact in the band)")
        if zoom:
            ax.set_xlim(centre[0] - 40, centre[0] + 40)
            ax.set_ylim(centre[1] + 40, centre[1] - 40)
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0].legend(loc="lower left", fontsize=8)
    exact = row["exact"]
    fig.suptitle(f"{args.map} row {args.scen}: refined {path_length(refined) / exact:.5f} x the optimum, "
                 f"polished {path_length(polished) / exact:.5f} x (band {width:g} px, light)")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
