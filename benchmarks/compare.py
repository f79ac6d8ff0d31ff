"""mnhs-taichi side by side with the planners people use today, on the same problems, in one run.

    pip install -e ".[bench]"
    python benchmarks/compare.py [--runs 3] [--quick]

For each problem and planner: path length (px), ratio to the best known length, wall time (median
of ``--runs`` runs after a warm-up; Theta*, pure Python, runs once), and whether the path is
collision-free under this project's float64 check. Writes the markdown table to
``benchmarks/results/compare.md`` as well as printing it.

Best known length: the exact any-angle optimum on every problem, from this project's exact planner
(``planner="exact"``; on rectangle maps it is checked against the rectangle oracle too). The Moving
AI rows also show the published 8-connected optimum.

Peers, each through its documented API:
- grid MNHS (this project, alpha 1 and 2), 8-connected, no corner cutting;
- scikit-image ``graph.route_through_array`` (MCP_Geometric, fully connected, geometric costs);
- OMPL 2.0.1: BIT* and RRT* (path-length objective, 1 s budget), RRTConnect then ``simplifyMax``.
  Their motion check is our float64 rule itself (a Python ``MotionValidator``), not OMPL's
  sampled default, which steps through one-pixel walls; states are valid in free cells;
- Theta* (Daniel et al. 2010), ``benchmarks/theta_star.py``, on our line of sight.
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from mnhs_taichi.maps.movingai import read_scenarios

MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"

RESULTS = Path(__file__).resolve().parent / "results"
PAPER_MAPS = ["no_obstacle", "one_obstacle", "complex_1", "complex_2", "far_gap", "switchback", "figure1_maze", "maze"]
MOVINGAI_MAPS = ["den312d", "Berlin_0_256", "maze512-1-0", "maze512-4-0", "random512-10-0", "random512-25-0",
                 "8room_000", "32room_000"]


class Problem:
    def __init__(self, grid_map, start, goal, octile=math.nan, label=""):
        self.map, self.start, self.goal, self.octile = grid_map, start, goal, octile
        self.label = label or f"{grid_map.name} {start}->{goal}"


def problems(quick: bool) -> list[Problem]:
    from mnhs_taichi import load_map
    from mnhs_taichi.maps.grid import resolve_endpoints

    out = []
    for name in PAPER_MAPS[:4] if quick else PAPER_MAPS:
        m = load_map(ROOT / "maps" / f"{name}.png")
        start, goal = resolve_endpoints(m.free)
        out.append(Problem(m, start, goal, label=name))
    for name in MOVINGAI_MAPS[:3] if quick else MOVINGAI_MAPS:
        m = load_map(MOVINGAI / f"{name}.map")
        scen = read_scenarios(MOVINGAI / f"{name}.map.scen")
        for row in ([scen[-1]] if quick else [scen[-1], scen[int(len(scen) * 0.75)]]):
            out.append(Problem(m, row.start, row.goal, row.optimal,
                               f"{name} {row.start}->{row.goal}"))
    return out


def run_ours(problem, sight):
    from mnhs_taichi import plan

    return plan(problem.map, problem.start, problem.goal, seed=0).path


def grid_mnhs(alpha):
    def run(problem, sight):
        from mnhs_taichi.search.mnhs import mnhs_grid

        found = mnhs_grid(problem.map.free, problem.start, problem.goal, alpha=alpha)
        return found.path + 0.5

    return run


def run_skimage(problem, sight):
    from skimage.graph import route_through_array

    costs = np.where(problem.map.free, 1.0, -1.0)  # negative = impassable
    cells, _ = route_through_array(costs, problem.start[::-1], problem.goal[::-1], fully_connected=True,
                                   geometric=True)
    return np.asarray(cells, dtype=np.float64)[:, ::-1] + 0.5


def ompl_planner(kind: str):
    def run(problem, sight):
        from ompl import base as ob
        from ompl import geometric as og

        from mnhs_taichi.geometry import segment_blocked

        free = problem.map.free
        height, width = free.shape
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, 0.0)
        bounds.setHigh(0, float(width))
        bounds.setLow(1, 0.0)
        bounds.setHigh(1, float(height))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)

        def valid(state):
            x, y = state[0], state[1]
            return 0.0 < x < width and 0.0 < y < height and bool(free[int(y), int(x)])

        class ExactMotion(ob.MotionValidator):
            def checkMotion(self, *args):
                a, b = args[0], args[1]
                return not segment_blocked(free, (a[0], a[1]), (b[0], b[1]))

        si.setStateValidityChecker(valid)
        motion = ExactMotion(si)
        si.setMotionValidator(motion)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        start, goal = space.allocState(), space.allocState()
        start[0], start[1] = problem.start[0] + 0.5, problem.start[1] + 0.5
        goal[0], goal[1] = problem.goal[0] + 0.5, problem.goal[1] + 0.5
        pdef.setStartAndGoalStates(start, goal)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = {"BIT*": og.BITstar, "RRT*": og.RRTstar, "RRTConnect": og.RRTConnect}[kind](si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(1.0 if kind != "RRTConnect" else 10.0)
        if not pdef.hasExactSolution():
            return np.zeros((0, 2))
        path = pdef.getSolutionPath()
        if kind == "RRTConnect":
            og.PathSimplifier(si).simplifyMax(path)
        return np.asarray([(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())])

    return run


def run_theta(problem, sight):
    from theta_star import theta_star

    return theta_star(sight, problem.start, problem.goal)[0]


PLANNERS = [
    ("mnhs-taichi (paper defaults)", run_ours, None),
    ("grid MNHS alpha=1", grid_mnhs(1), None),
    ("grid MNHS alpha=2", grid_mnhs(2), None),
    ("scikit-image MCP (8-conn.)", run_skimage, None),
    ("OMPL BIT* (1 s)", ompl_planner("BIT*"), None),
    ("OMPL RRT* (1 s)", ompl_planner("RRT*"), None),
    ("OMPL RRTConnect + simplify", ompl_planner("RRTConnect"), None),
    ("Theta* (Python)", run_theta, 1),
]


def write_summary(lines: list[str], path: Path) -> None:
    """One row per problem, one 'ratio / time' cell per planner ('x' = not collision-free or none)."""
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in lines if line.startswith("| ") and
            not line.startswith("| problem")]
    planners = list(dict.fromkeys(r[3] for r in rows))
    problems = list(dict.fromkeys(r[0] for r in rows))
    cell = {(r[0], r[3]): (r[5], r[6], r[7]) for r in rows}
    best = {r[0]: r[1] for r in rows}
    out = [lines[0], "", "Each cell: length / best known, then wall time s. **x** = no collision-free path.", "",
           "| problem | best known px | " + " | ".join(planners) + " |", "|---|---:|" + "---:|" * len(planners)]
    for problem in problems:
        cells = []
        for planner in planners:
            ratio, seconds, free = cell.get((problem, planner), ("nan", "-", "no"))
            cells.append(f"{float(ratio):.5f} / {seconds}" if free == "yes" else f"**x** / {seconds}")
        out.append(f"| {problem} | {best[problem]} | " + " | ".join(cells) + " |")
    path.write_text("\n".join(out) + "\n")
    print("\n".join(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="fewer problems, no Theta*")
    parser.add_argument("--skip", action="append", default=[], help="skip planners whose name contains this")
    parser.add_argument("--summarise", type=Path, help="only rebuild the summary table from a full table file")
    args = parser.parse_args()
    if args.summarise:
        write_summary(args.summarise.read_text().splitlines(), args.summarise.with_name(
            args.summarise.stem + "_summary.md"))
        return

    import mnhs_taichi
    from mnhs_taichi import PlannerConfig, plan
    from mnhs_taichi.geometry import path_length, validate_path
    from mnhs_taichi.oracles.rectangles import NotRectangles, any_angle_optimum
    from mnhs_taichi.sight import TaichiSight

    try:
        from ompl import util as ou

        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        ou.RNG.setSeed(1)
    except Exception as error:  # the table says which peers ran; a missing one is not fatal
        print(f"note: OMPL not available ({error}); install the bench extra", file=sys.stderr)
    arch = mnhs_taichi.init("cpu")
    planners = [p for p in PLANNERS if not any(s in p[0] for s in args.skip)]
    if args.quick:
        planners = [p for p in planners if not p[0].startswith("Theta")]
    cases = problems(args.quick)
    warm = cases[0]
    warm_sight = TaichiSight(warm.map.free)
    for _, run, _ in planners:
        if run is not run_theta:
            try:
                run(warm, warm_sight)
            except ImportError:
                pass

    lines = [f"Machine: {os.cpu_count()} CPU cores, Taichi {arch}; median of {args.runs} runs after a warm-up "
             "(Theta*: one run). Lengths px; ratio = length / best known; 'free' = passes the float64 check.", "",
             "| problem | best known | octile opt. | planner | length | ratio | time s | free |",
             "|---|---:|---:|---|---:|---:|---:|---|"]
    print("\n".join(lines), flush=True)
    for case in cases:
        sight = TaichiSight(case.map.free)
        rows = []
        for name, run, runs in planners:
            lengths, times, valid = [], [], True
            try:
                for _ in range(runs or args.runs):
                    t0 = time.perf_counter()
                    path = run(case, sight)
                    times.append(time.perf_counter() - t0)
                    ok = len(path) > 0 and validate_path(case.map.free, path)
                    valid &= ok
                    lengths.append(path_length(path) if len(path) else math.inf)
            except ImportError as error:
                print(f"note: {name} skipped ({error})", file=sys.stderr)
                continue
            rows.append((name, float(np.median(lengths)), float(np.median(times)), valid))
        # Every row against the exact optimum (this project's exact planner), cross-checked with the
        # rectangle oracle where the map is one of separate rectangles.
        best = plan(case.map, case.start, case.goal, PlannerConfig(planner="exact")).length
        best_note = f"{best:.2f} (exact)"
        try:
            oracle = any_angle_optimum(case.map.free, np.add(case.start, 0.5), np.add(case.goal, 0.5))
            if abs(oracle - best) > 1e-6 * best:
                raise SystemExit(f"compare.py: the exact planner ({best}) disagrees with the oracle ({oracle})")
        except NotRectangles:
            pass
        for name, length, seconds, valid in rows:
            ratio = length / best if math.isfinite(length) and best == best else math.nan
            octile = f"{case.octile:.2f}" if case.octile == case.octile else "-"
            line = (f"| {case.label} | {best_note} | {octile} | {name} | {length:.2f} | {ratio:.5f} | "
                    f"{seconds:.2f} | {'yes' if valid else '**no**'} |")
            lines.append(line)
            print(line, flush=True)
    RESULTS.mkdir(exist_ok=True)
    full = RESULTS / ("compare_quick.md" if args.quick else "compare.md")
    full.write_text("\n".join(lines) + "\n")
    write_summary(lines, full.with_name(full.stem + "_summary.md"))
    sys.stdout.flush()
    # OMPL's nanobind bindings report "leaked instances" at interpreter exit; skip that noise.
    os._exit(0)


if __name__ == "__main__":
    main()
