"""The default planner on the Moving AI problems of ``exact_optima.json``, against their exact optimum.

    python benchmarks/movingai.py [--maps 8room_000 ...] [--every K] [--seed 0]

For every row (or every K-th): the exact optimum (from the independent reference file), then

- the default planner (the fusion: seeded EA + MNHS + refinement): length / exact, the EA's own best
  path / exact (before refinement), its time per stage, and whether the seed-path fallback was used;
- whether the default path is in the optimal homotopy class (``homotopy.same_class`` with the exact
  planner's path; a path within 1e-6 of the optimum counts as in it, a tie), and whether its EA
  ran leg by leg (``legs.py``);
- the exact planner of this project (``planner="exact"``): its time and whether it matches the
  reference to 1e-6, twice: as the app runs it (one query: the grid route or the interval search,
  ``exact/intervals.py``), and on the map prepared for many queries (``mnhs_taichi.exact.prepare``:
  the sparse visibility graph built once per map, after that map's rows, its build time in the
  summary, as Polyanya's mesh is built once);
- 8-connected grid MNHS with alpha = 1 (A*): its time; the corner search alone (the exact planner
  off the CPU backend, ``shortest_path(..., corners=True)``): its time, its length checked;
- with ``--polyanya BIN --meshes DIR``: Polyanya (Cui, Harabor and Grastien, IJCAI 2017), the exact
  any-angle planner on navigation meshes, on the same rows in the same run, and our two planners'
  times as ratios to its time. ``BIN`` is its scenario runner, built by the user from a public copy,
  outside this repository (nothing of Polyanya is in it); ``DIR`` holds a mesh ``<map>.mesh`` for
  each map, made from the ``.map`` files with Polyanya's own utilities. The rows go to it as a
  Moving AI scenario file with the cell centres as points; its time is the search time it reports
  (the mesh loaded once per map), its length is checked against the exact optimum.

Warm: Taichi's kernels are compiled on a first problem before anything is timed. Prints a markdown
table and a summary, and (unless ``--maps`` picks some maps) writes both to
``benchmarks/results/movingai.md``.
"""

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mnhs_taichi import PlannerConfig, plan
from mnhs_taichi.output.files import write_atomic
from mnhs_taichi.exact import prepare, shortest_path
from mnhs_taichi.exact.corners import corner_graph
from mnhs_taichi.geometry.homotopy import obstacle_points, same_class
from mnhs_taichi.maps import load_map

ROOT = Path(__file__).resolve().parents[1]

MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"
RESULTS = ROOT / "benchmarks" / "results" / "movingai.md"
FALLBACK = "seed path, refined"


def timed(grid_map, row, config: PlannerConfig, seed: int):
    t0 = time.perf_counter()
    result = plan(grid_map, tuple(row["start"]), tuple(row["goal"]), config, seed=seed)
    return result, time.perf_counter() - t0


def timed_corner_search(free, row) -> float:
    """Seconds of ``shortest_path(..., corners=True)`` on the row: the corner search, as the exact
    planner runs it off the CPU backend (the interval search's reference)."""
    ends = [(row[k][0] + 0.5, row[k][1] + 0.5) for k in ("start", "goal")]
    t0 = time.perf_counter()
    vertices, length, _ = shortest_path(free, *ends, graph=corner_graph(free), corners=True)
    seconds = time.perf_counter() - t0
    if abs(length - row["exact"]) > 1e-6 * row["exact"] + 2e-6:
        raise SystemExit(f"movingai.py: error: the corner search gives {length} on {row['map']} "
                         f"{row['scen_index']}")
    return seconds


def polyanya(binary: Path, meshes: Path, rows) -> dict:
    """{(map, scen_index): (seconds, length)} from the user's Polyanya scenario runner, one run of it
    per map (its output: a header, then ``index;micro;...;length;gridcost`` a row)."""
    found = {}
    with tempfile.TemporaryDirectory() as folder:
        for name in sorted({row["map"] for row in rows}):
            mesh = meshes / (name.removesuffix(".map") + ".mesh")
            if not mesh.is_file():
                raise SystemExit(f"movingai.py: error: no Polyanya mesh {mesh}")
            mine = [row for row in rows if row["map"] == name]
            scen = Path(folder) / f"{name}.scen"
            scen.write_text("version 1\n" + "".join(
                f"0\t{name}\t0\t0\t{r['start'][0] + 0.5}\t{r['start'][1] + 0.5}\t{r['goal'][0] + 0.5}\t"
                f"{r['goal'][1] + 0.5}\t{r['octile']}\n" for r in mine))
            try:
                done = subprocess.run([str(binary), str(mesh), str(scen)], capture_output=True, text=True, timeout=3600)
            except OSError as error:
                raise SystemExit(f"movingai.py: error: cannot run {binary}: {error.strerror}") from None
            except subprocess.TimeoutExpired:
                raise SystemExit(f"movingai.py: error: {binary} on {mesh.name}: no answer in an hour") from None
            answers = [line.split(";") for line in done.stdout.splitlines() if line[:1].isdigit()]
            if done.returncode != 0 or len(answers) != len(mine):
                raise SystemExit(f"movingai.py: error: {binary} on {mesh.name}: exit status {done.returncode}, "
                                 f"{len(answers)} answers for {len(mine)} rows")
            for row, fields in zip(mine, answers):
                found[row["map"], row["scen_index"]] = (float(fields[1]) * 1e-6, float(fields[7]))
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--maps", nargs="*", help="map names (default: all of exact_optima.json)")
    parser.add_argument("--every", type=int, default=1, help="every K-th row only (default 1: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--optima", type=Path, default=MOVINGAI / "exact_optima.json")
    parser.add_argument("--polyanya", type=Path, metavar="BIN", help="a Polyanya scenario runner, built by you")
    parser.add_argument("--meshes", type=Path, metavar="DIR", help="its meshes, <map>.mesh for each map")
    args = parser.parse_args(argv)
    if (args.polyanya is None) != (args.meshes is None):
        parser.error("--polyanya and --meshes go together")
    if not args.optima.exists():
        print(f"movingai.py: error: {args.optima} not found", file=sys.stderr)
        return 2
    rows = json.loads(args.optima.read_text())
    if args.maps:
        wanted = {name.removesuffix(".map") for name in args.maps}
        rows = [row for row in rows if row["map"].removesuffix(".map") in wanted]
    rows = rows[::max(1, args.every)]
    maps = {name: load_map(args.optima.parent / name) for name in sorted({row["map"] for row in rows})}
    rival = polyanya(args.polyanya, args.meshes, rows) if args.polyanya else {}

    import mnhs_taichi

    arch = mnhs_taichi.init("cpu")
    warm = rows[0]
    for planner in ("ea", "exact"):
        timed(maps[warm["map"]], warm, PlannerConfig(planner=planner, generations=2), args.seed)
    tiny = np.ones((8, 8), dtype=bool)   # the prepared map's kernels too, on a wall
    tiny[4, 1:7] = False
    prepare(tiny)
    shortest_path(tiny, (0.5, 0.5), (7.5, 7.5))

    header = ("| map | scen | exact px | default / exact | EA / exact | optimal class | legs | fallback | default s "
              "| stages s (seed, generations, refine) | exact planner s | exact ok | prepared exact ms | prepared ok "
              "| grid A* s | corner search s |")
    rule = "|---|---:|---:|---:|---:|---|---|---|---:|---|---:|---|---:|---|---:|---:|"
    if rival:
        header += (" Polyanya ms | Polyanya / exact | exact / Polyanya time | prepared exact / Polyanya time "
                   "| default / Polyanya time |")
        rule += "---:|---:|---:|---:|---:|"
    lines = [header, rule]
    obstacles = {name: obstacle_points(m.free) for name, m in maps.items()}
    in_class, by_kind, slower = 0, {}, []
    ratios, ea_ratios, fallbacks, times, exact_times, grid_times, mismatches = [], [], 0, [], [], [], 0
    rival_times, rival_lengths, exact_over, prepared_over, default_over = [], [], [], [], []
    prepared_times, builds, corner_times = [], {}, []

    def matches(result, exact):
        return abs(result.length - exact) <= 1e-6 * exact + 2e-6

    for name in maps:   # the rows map by map: the lazy runs first, then the map prepared
        grid_map, mine = maps[name], [row for row in rows if row["map"] == name]
        cells = []
        for row in mine:
            fused, t_fused = timed(grid_map, row, PlannerConfig(), args.seed)
            ours, t_exact = timed(grid_map, row, PlannerConfig(planner="exact"), args.seed)
            _grid, t_grid = timed(grid_map, row, PlannerConfig(planner="mnhs", alpha=1), args.seed)
            t_corners = timed_corner_search(grid_map.free, row)
            cells.append((fused, t_fused, ours, t_exact, t_grid, t_corners))
            print(f"[{len(times) + len(cells)}/{len(rows)}] {name} {row['scen_index']}: default {t_fused:.2f} s, "
                  f"exact {t_exact:.3f} s", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        visibility = prepare(grid_map)
        builds[name] = (time.perf_counter() - t0, len(visibility.nodes), visibility.edges)
        for row, (fused, t_fused, ours, t_exact, t_grid, t_corners) in zip(mine, cells):
            prepared, t_prepared = timed(grid_map, row, PlannerConfig(planner="exact"), args.seed)
            exact = row["exact"]
            ratio = fused.length / exact
            ea_ratio = fused.ea_length / exact
            fell_back = any(FALLBACK in note for note in fused.notes)
            in_legs = any("evolved in legs" in note for note in fused.notes)
            optimal_class = ratio <= 1 + 1e-6 or same_class(fused.path, ours.path, grid_map.free, obstacles[name])
            in_class += optimal_class
            kind = by_kind.setdefault(name.removesuffix(".map"), [0, 0, []])
            kind[0] += optimal_class
            kind[1] += 1
            kind[2].append(ratio)
            slower.append(t_fused / max(t_grid, 1e-9))
            ratios.append(ratio)
            times.append(t_fused)
            exact_times.append(t_exact)
            corner_times.append(t_corners)
            prepared_times.append(t_prepared)
            grid_times.append(t_grid)
            fallbacks += fell_back
            mismatches += (not matches(ours, exact)) + (not matches(prepared, exact))
            if math.isfinite(ea_ratio):
                ea_ratios.append(ea_ratio)
            t = fused.timings
            generations = t.get("kernel", 0.0) + t.get("mnhs", 0.0) + t.get("ea", 0.0)
            stages = f"{t.get('seed', 0.0):.2f}, {generations:.2f}, {t.get('refine', 0.0):.2f}"
            line = (f"| {name.removesuffix('.map')} | {row['scen_index']} | {exact:.3f} | {ratio:.6f} | "
                    f"{ea_ratio:.4f} | {'yes' if optimal_class else 'no'} | {f'beta {fused.beta}' if in_legs else 'no'} | "
                    f"{'yes' if fell_back else 'no'} | {t_fused:.2f} | {stages} | {t_exact:.3f} | "
                    f"{'yes' if matches(ours, exact) else 'NO'} | {1e3 * t_prepared:.2f} | "
                    f"{'yes' if matches(prepared, exact) else 'NO'} | {t_grid:.3f} | {t_corners:.3f} |")
            if rival:
                t_rival, rival_length = rival[name, row["scen_index"]]
                rival_times.append(t_rival)
                rival_lengths.append(rival_length / exact)
                exact_over.append(t_exact / t_rival)
                prepared_over.append(t_prepared / t_rival)
                default_over.append(t_fused / t_rival)
                line += (f" {1e3 * t_rival:.3f} | {rival_length / exact:.8f} | {exact_over[-1]:.0f}x | "
                         f"{prepared_over[-1]:.1f}x | {default_over[-1]:.0f}x |")
            lines.append(line)

    def spread(values, fmt):
        return f"median {fmt(statistics.median(values))}, max {fmt(max(values))}" if values else "none"

    n = len(rows)
    within = f"{sum(r <= 1.001 for r in ratios)} of {n} within 1.001, {sum(r <= 1.0001 for r in ratios)} within 1.0001"
    summary = [
        f"{n} problems, seed {args.seed}, Taichi on {arch}, one process on this machine.",
        f"- default / exact: {spread(ratios, lambda v: f'{v:.6f}')}; {within}",
        f"- EA alone / exact: {spread(ea_ratios, lambda v: f'{v:.4f}')} ({n - len(ea_ratios)} rows without an EA path)",
        (f"- in the optimal homotopy class: {in_class} of {n}; per map (in class / rows, worst ratio): "
         + "; ".join(f"{name} {a}/{b}, {max(r):.6f}" for name, (a, b, r) in by_kind.items())),
        f"- seed-path fallback used on {fallbacks} of {n}",
        f"- default planner time: {spread(times, lambda v: f'{v:.2f} s')}; {sum(t <= 1.0 for t in times)} of {n} within 1 s",
        (f"- exact planner: {2 * n - mismatches} of {2 * n} runs equal to the reference to 1e-6; one query (lazy) "
         f"{spread(exact_times, lambda v: f'{v:.3f} s')}; on the prepared map "
         f"{spread(prepared_times, lambda v: f'{1e3 * v:.1f} ms')}"),
        (f"- the corner search alone (the exact planner off the CPU backend): "
         f"{spread(corner_times, lambda v: f'{v:.3f} s')}; exact planner / corner search time: "
         f"{spread([a / b for a, b in zip(exact_times, corner_times)], lambda v: f'{v:.3f}')}"),
        ("- preparing a map for exact queries (corners, visibility edges, seconds): "
         + "; ".join(f"{name.removesuffix('.map')} {c}, {e}, {t:.2f} s" for name, (t, c, e) in builds.items())),
        (f"- grid A* (MNHS alpha 1, 8-connected): {spread(grid_times, lambda v: f'{v:.3f} s')}; "
         f"default / grid A* time: {spread(slower, lambda v: f'{v:.1f}x')}"),
    ]
    if rival:
        summary.append(
            f"- Polyanya ({args.polyanya}): length / exact {spread(rival_lengths, lambda v: f'{v:.8f}')} "
            f"(least {min(rival_lengths):.8f}); time {spread(rival_times, lambda v: f'{1e3 * v:.2f} ms')}; "
            f"our exact planner's time / Polyanya's: one query {spread(exact_over, lambda v: f'{v:.0f}x')}, "
            f"on the prepared map {spread(prepared_over, lambda v: f'{v:.1f}x')}; "
            f"the default planner's / Polyanya's {spread(default_over, lambda v: f'{v:.0f}x')}")
    text = "\n".join(summary) + "\n\n" + "\n".join(lines) + "\n"
    print(text)
    if not args.maps:   # a run on some maps only does not replace the table of all of them
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(RESULTS, f"`python benchmarks/movingai.py {' '.join(argv or sys.argv[1:])}`\n\n" + text)
    return 0 if mismatches == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
