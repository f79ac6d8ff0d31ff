"""End-to-end planner benchmark: the paper workload warm, per-stage split, quality, and scaling.

    python benchmarks/planner.py [--runs 3] [--no-plots]

Tables (markdown) on stdout and in ``benchmarks/results/planner.md``; plots in
``benchmarks/results/scaling_size.png`` and ``scaling_beta.png`` (needs matplotlib, the bench extra).
"""

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"
STAGES = ("prepare", "seed", "kernel", "mnhs", "ea", "refine", "validate")


def median_plan(m, config, runs):
    from mnhs_taichi import plan

    plan(m, config=config, seed=0)  # warm-up
    results, times = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        results.append(plan(m, config=config, seed=0))
        times.append(time.perf_counter() - t0)
    k = int(np.argsort(times)[len(times) // 2])
    return results[k], times[k]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args()

    import cv2

    import mnhs_taichi
    from mnhs_taichi import GridMap, PlannerConfig, load_map
    from mnhs_taichi.oracles.rectangles import NotRectangles, any_angle_optimum

    arch = mnhs_taichi.init("cpu")
    out = [f"# planner benchmark (Taichi {arch}, median of {args.runs} warm runs, paper defaults)", "",
           "## the paper's maps and ours, 1000 px", "",
           "| map | length px | exact optimum | ratio | EA alone px | beta | total s | "
           + " | ".join(f"{s} s" for s in STAGES) + " |",
           "|---|---:|---:|---:|---:|---:|---:|" + "---:|" * len(STAGES)]
    drawn = []
    for name in ("no_obstacle", "one_obstacle", "complex_1", "complex_2", "far_gap", "switchback",
                 "figure1_maze", "maze"):
        m = load_map(ROOT / "maps" / f"{name}.png")
        result, seconds = median_plan(m, PlannerConfig(), args.runs)
        drawn.append((name, m.free, result))
        try:
            optimum = any_angle_optimum(m.free, result.path[0], result.path[-1])
            exact, ratio = f"{optimum:.3f}", f"{result.length / optimum:.6f}"
        except NotRectangles:
            exact, ratio = "-", "-"
        stages = " | ".join(f"{result.timings.get(s, 0.0):.3f}" for s in STAGES)
        out.append(f"| {name} | {result.length:.3f} | {exact} | {ratio} | {result.ea_length:.3f} | {result.beta} | "
                   f"{seconds:.2f} | {stages} |")
        print(out[-1], flush=True)

    base = load_map(ROOT / "maps" / "complex_1.png").free.astype(np.uint8)
    sizes = [500, 1000, 2000, 4000]
    size_rows = []
    out += ["", "## scaling with map size (complex_1 scaled, paper defaults)", "",
            "| map | total s | " + " | ".join(f"{s} s" for s in STAGES) + " |", "|---|---:|" + "---:|" * len(STAGES)]
    for size in sizes:
        free = cv2.resize(base, (size, size), interpolation=cv2.INTER_NEAREST).astype(bool)
        result, seconds = median_plan(GridMap(free=free, name=f"c1_{size}"), PlannerConfig(), args.runs)
        size_rows.append([seconds] + [result.timings.get(s, 0.0) for s in STAGES])
        out.append(f"| {size} x {size} | {seconds:.2f} | " + " | ".join(f"{v:.3f}" for v in size_rows[-1][1:]) + " |")
        print(out[-1], flush=True)

    betas = [5, 10, 20, 35, 50]
    beta_rows = []
    m = load_map(ROOT / "maps" / "complex_1.png")
    out += ["", "## scaling with beta (complex_1, 1000 px, seeding on, beta fixed)", "",
            "| beta | length px | total s | " + " | ".join(f"{s} s" for s in STAGES) + " |",
            "|---:|---:|---:|" + "---:|" * len(STAGES)]
    for beta in betas:
        result, seconds = median_plan(m, PlannerConfig(beta=beta, grow_beta=False), args.runs)
        beta_rows.append([seconds] + [result.timings.get(s, 0.0) for s in STAGES])
        out.append(f"| {beta} | {result.length:.3f} | {seconds:.2f} | "
                   + " | ".join(f"{v:.3f}" for v in beta_rows[-1][1:]) + " |")
        print(out[-1], flush=True)

    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "planner.md").write_text("\n".join(out) + "\n")
    print("\n".join(out))
    if not args.no_plots:
        plot(sizes, np.array(size_rows), "map side (px)", "planning time vs map size (complex_1)",
             RESULTS / "scaling_size.png")
        plot(betas, np.array(beta_rows), "beta (waypoints per individual)", "planning time vs beta (complex_1)",
             RESULTS / "scaling_beta.png")
        draw_paths(drawn, RESULTS / "paths.png")


def draw_paths(drawn, path: Path) -> None:
    """Each example map with the planned path (red) and its waypoints."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(12, 6.4), dpi=100)
    for ax, (name, free, result) in zip(axes.ravel(), drawn):
        height, width = free.shape
        ax.imshow(free, cmap="gray", vmin=0, vmax=1, extent=(0, width, height, 0), interpolation="nearest")
        ax.plot(result.path[:, 0], result.path[:, 1], "-", color="#e8283c", lw=2)
        ax.plot(result.path[1:-1, 0], result.path[1:-1, 1], "o", color="#ffbe00", ms=3)
        ax.set_title(f"{name}: {result.length:.1f} px", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot(x, rows: np.ndarray, xlabel: str, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    bottom = np.zeros(len(x))
    for k, stage in enumerate(STAGES):
        values = rows[:, k + 1]
        ax.bar([str(v) for v in x], values, bottom=bottom, label=stage)
        bottom += values
    ax.plot([str(v) for v in x], rows[:, 0], "k.-", label="wall time")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("seconds (warm, median)")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()
