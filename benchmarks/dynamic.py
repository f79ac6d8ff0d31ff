"""Moving obstacles: every shipped scenario, many seeds, four ways to re-plan, one controller.

    python benchmarks/dynamic.py [--seeds 20] [--baseline-seeds 20] [--jobs 2] [--scenarios crossing ...]

The re-planners (``mnhs_taichi.sim.replanners``): ``warm`` (ours: one engine kept all run long),
``scratch`` (a new fused planner at every re-plan), ``grid`` (8-connected grid A*, MNHS alpha = 1,
from the robot's cell at every re-plan, pulled taut), ``dstar`` (D* Lite, one incremental search kept
all run long, pulled taut). Seed s > 0 also shifts every obstacle's phase at random
(``sim.world.shifted``). ``--baseline-seeds`` runs the other re-planners on the first seeds only, and
``--seeds-for dstar=5`` one of them on fewer still (a D* Lite run among a thousand people takes
minutes); the slowest re-planners' runs start first. Each run is one process with Taichi on one thread;
``--jobs`` runs that many side by side (their latencies are then measured beside one another). Exits 1
if any run collides.

Prints a markdown table (success, collisions, time to goal / the static lower bound, re-plan latency
median / p95 / max, the share of re-plans that found a path, and of every ``--shadow-every``-th warm
re-plan (at most 4 a run), how often warm found a path where the scratch planner, run in shadow on
the same grids after the run, found one) and writes it, the per-run metrics and a
figure of seed 0's trajectories to ``benchmarks/results/dynamic.{md,json,png}`` (the JSON keeps the
trajectories of seed 0 only); each run's metrics also go to ``dynamic.runs.jsonl`` there as it ends.
"""

import argparse
import json
import sys
import time
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from mnhs_taichi.output.files import write_atomic
from mnhs_taichi.sim.config import REPLANNERS

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "maps" / "scenarios"
RESULTS = ROOT / "benchmarks" / "results"
SHADOW_MOST = 4   # re-plans of one run checked against the scratch planner in shadow


def _scenario(name: str):
    from mnhs_taichi.maps import load_map
    from mnhs_taichi.sim.scenario import load_scenario

    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    return scenario, load_map(scenario.map_path(ROOT / "maps"))


def lower_bound(name: str) -> float:
    """The exact static optimum px of a scenario (the robot's radius, no moving obstacles)."""
    from mnhs_taichi import PlannerConfig, plan

    scenario, grid_map = _scenario(name)
    return plan(grid_map, scenario.start, scenario.goal,
                PlannerConfig(planner="exact", radius=scenario.robot.radius)).length


def one_run(task) -> dict:
    name, replanner, seed, bound, shadow_every = task
    import mnhs_taichi
    from mnhs_taichi.sim import Simulation

    mnhs_taichi.init("cpu", threads=1)
    scenario, grid_map = _scenario(name)
    t0 = time.perf_counter()
    simulation = Simulation(scenario, grid_map, replanner=replanner, seed=seed, lower_bound=bound)
    samples = watch(simulation, shadow_every) if replanner == "warm" and shadow_every else []
    result = simulation.run()
    metrics = result.metrics()
    metrics["wall_s"] = time.perf_counter() - t0
    metrics["replan_all_ms"] = [round(v, 3) for v in result.replan_ms]
    if samples:
        metrics["shadow"] = shadow(simulation, samples, seed)
    return metrics


def watch(simulation, every: int) -> list:
    """Keeps every ``every``-th re-plan of the warm engine (at most SHADOW_MOST): its problem, the plan
    it was handed, the zones, and whether it found a path. Nothing is added to the timed re-plan
    but a copy of the plan."""
    samples, again = [], simulation.replanner.again

    def watched(problem, plan, zone, lost=False):
        found = again(problem, plan, zone, lost)
        if simulation.replanner.count % every == 0 and len(samples) < SHADOW_MOST:
            samples.append((problem, None if plan is None else np.array(plan), zone, lost, found is not None))
        return found

    simulation.replanner.again = watched
    return samples


def shadow(simulation, samples: list, seed: int) -> dict:
    """After the run, the scratch planner on each kept re-plan's own problem: how often it finds a
    path, and how often the warm engine found one where it did."""
    from mnhs_taichi.sim.replanners import Scratch

    scratch = Scratch(simulation.problem, simulation.config, seed + 10_000)
    answers = [(warm, scratch.again(problem, plan, zone, lost) is not None)
               for problem, plan, zone, lost, warm in samples]
    return {"sampled": len(answers), "scratch_found": sum(s for _, s in answers),
            "warm_found_where_scratch_did": sum(w and s for w, s in answers),
            "warm_found_where_scratch_did_not": sum(w and not s for w, s in answers)}


def table(runs: list[dict], names: list[str]) -> str:
    lines = [("| scenario | re-planner | runs | reached | collisions | time / lower bound (mean, max) | "
             "re-plans | found a path | warm found where scratch did (sampled) | re-plan ms median | p95 | max |"),
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name in names:
        for replanner in REPLANNERS:
            mine = [r for r in runs if r["scenario"] == name and r["replanner"] == replanner]
            if not mine:
                continue
            reached = [r for r in mine if r["reached"]]
            ratios = [r["time_to_goal"] / r["lower_bound_time"] for r in reached]
            latency = np.concatenate([r["replan_all_ms"] for r in mine]) if mine else np.zeros(0)
            replans = sum(r["replans"] for r in mine)
            found = sum(r["replans_found"] for r in mine)
            ratio = f"{np.mean(ratios):.3f}, {np.max(ratios):.3f}" if ratios else "-"
            shadows = [r["shadow"] for r in mine if "shadow" in r]
            both = sum(s["warm_found_where_scratch_did"] for s in shadows)
            scratch_found = sum(s["scratch_found"] for s in shadows)
            shadowed = f"{both}/{scratch_found} of {sum(s['sampled'] for s in shadows)}" if shadows else "-"
            lines.append(
                f"| {name} | {replanner} | {len(mine)} | {len(reached)}/{len(mine)} | "
                f"{sum(r['collisions'] for r in mine)} | {ratio} | {replans} | "
                f"{found / replans:.0%} | {shadowed} | {np.median(latency):.1f} | {np.percentile(latency, 95):.1f} | "
                f"{latency.max():.1f} |" if len(latency) else f"| {name} | {replanner} | {len(mine)} | - |")
    return "\n".join(lines)


def figure(runs: list[dict], names: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"warm": "tab:orange", "scratch": "tab:blue", "grid": "tab:green", "dstar": "tab:red"}
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 4.4))
    for ax, name in zip(np.atleast_1d(axes), names):
        scenario, grid_map = _scenario(name)
        ax.imshow(grid_map.free, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        for ob in scenario.obstacles:
            route = np.vstack([ob.path, ob.path[:1]]) if ob.mode == "loop" else ob.path
            ax.plot(route[:, 0], route[:, 1], ":", color="tab:purple", lw=1)
        for replanner in REPLANNERS:
            mine = [r for r in runs if r["scenario"] == name and r["replanner"] == replanner and r["seed"] == 0]
            for r in mine:
                track = np.asarray(r["trajectory"])
                ax.plot(track[:, 1], track[:, 2], color=colours[replanner], lw=1.2, label=replanner)
        ax.set_title(name)
        ax.set_xticks([])
        ax.set_yticks([])
    np.atleast_1d(axes)[0].legend(loc="lower left", fontsize=8)
    fig.suptitle("seed 0: the robot's trajectory (obstacle routes dotted)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenarios", nargs="*", default=sorted(p.stem for p in SCENARIOS.glob("*.toml")))
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--baseline-seeds", type=int, default=20)
    parser.add_argument("--seeds-for", nargs="*", default=[], metavar="REPLANNER=N",
                        help="fewer (or more) seeds for one re-planner, e.g. dstar=5")
    parser.add_argument("--replanners", nargs="*", default=list(REPLANNERS), choices=REPLANNERS)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--shadow-every", type=int, default=8, help="check every K-th warm re-plan against the "
                        "scratch planner after the run (0: none)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    counts = {r: args.seeds if r == "warm" else args.baseline_seeds for r in args.replanners}
    for item in args.seeds_for:
        replanner, _, n = item.partition("=")
        if replanner not in counts or not n.isdigit():
            parser.error(f"--seeds-for {item}: expected REPLANNER=N with one of {', '.join(args.replanners)}")
        counts[replanner] = int(n)
    bounds = {name: lower_bound(name) for name in args.scenarios}
    # The slowest re-planners first, so that the last runs to finish are short ones.
    slowest = ("dstar", "scratch", "grid", "warm")
    tasks = [(name, replanner, seed, bounds[name], args.shadow_every)
             for replanner in sorted(args.replanners, key=slowest.index) for name in args.scenarios
             for seed in range(counts[replanner])]
    runs, t0 = [], time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    finished = args.out / "dynamic.runs.jsonl"   # each run as it ends: a long benchmark cut short keeps them
    finished.write_text("")
    with get_context("spawn").Pool(args.jobs) as pool, finished.open("a") as log:
        for k, metrics in enumerate(pool.imap_unordered(one_run, tasks), 1):
            runs.append(metrics)
            log.write(json.dumps({key: value for key, value in metrics.items() if key != "trajectory"}) + "\n")
            log.flush()
            print(f"[{k}/{len(tasks)} {time.perf_counter() - t0:.0f} s] {metrics['scenario']} {metrics['replanner']} "
                  f"seed {metrics['seed']}: reached {metrics['reached']}, collisions {metrics['collisions']}, "
                  f"p95 {metrics['replan_ms']['p95']} ms", file=sys.stderr, flush=True)
    runs.sort(key=lambda r: (r["scenario"], REPLANNERS.index(r["replanner"]), r["seed"]))
    text = table(runs, args.scenarios)
    print(text)
    fewer = f"--seeds-for {' '.join(args.seeds_for)} " if args.seeds_for else ""
    write_atomic(args.out / "dynamic.md",
                 f"`python benchmarks/dynamic.py --seeds {args.seeds} --baseline-seeds {args.baseline_seeds} {fewer}"
                 f"--replanners {' '.join(args.replanners)} --jobs {args.jobs} --shadow-every {args.shadow_every} "
                 f"--scenarios {' '.join(args.scenarios)}`, "
                 f"{time.perf_counter() - t0:.0f} s\n\n{text}\n")
    figure(runs, args.scenarios, args.out / "dynamic.png")
    for run in runs:   # the figure's trajectories are kept; the rest would make the file large
        if run["seed"] != 0:
            run.pop("trajectory")
    write_atomic(args.out / "dynamic.json", json.dumps(runs))
    return 0 if all(r["collisions"] == 0 for r in runs) else 1   # a collision anywhere fails the benchmark


if __name__ == "__main__":
    sys.exit(main())
