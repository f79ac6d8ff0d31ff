"""The planning grids of a crowd: ``Occupancy.at`` (the map with the obstacles' zones drawn in, the
same grown by the robot radius, and the clearance bound) on the shipped crowd scenarios, and the
exact clearance check of a path (``keeps_clearance``) on the same grids.

    python benchmarks/grids.py [--samples 40]

For each scenario, ``--samples`` moments spread over its first 30 s: the obstacles sensed there, as
the simulator senses them, their zones, and the robot at its start. Prints per scenario the zones,
the runs the grown grid is painted from, and the median milliseconds (each the least of 3 runs) of
each step of the numpy drawing: ``runs``, ``paint``, ``gap_bound``, then its ``at`` whole, then ``at``
as it runs on the CPU backend (one kernel launch draws the zones; with its maximum), then the exact
check of the straight line from the start to the goal, whatever it meets. Taichi on one thread.
"""

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "maps" / "scenarios"


def timed(call, repeats: int = 3) -> tuple[float, object]:
    """The least of ``repeats`` runs of ``call()`` in ms (the machine is shared), and its value."""
    best, value = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = call()
        best = min(best, (time.perf_counter() - t0) * 1e3)
    return best, value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=["crowd", "crowd100", "crowd1000"])
    parser.add_argument("--samples", type=int, default=40)
    args = parser.parse_args(argv)

    import mnhs_taichi
    from mnhs_taichi import drawing
    from mnhs_taichi.geometry import keeps_clearance
    from mnhs_taichi.sim import SimConfig, Simulation, load_scenario
    from mnhs_taichi.sim.occupancy import gap_bound, paint, runs
    from mnhs_taichi.sim.world import sense, zones

    mnhs_taichi.init("cpu", threads=1)   # as a simulation runs in benchmarks/dynamic.py
    compiled, config = drawing.compiled, SimConfig()
    print("| scenario | zones (median) | grown runs (median) | runs ms | paint ms | gap_bound ms "
          "| at by numpy ms | at ms (median, max) | exact clearance check ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.scenarios:
        simulation = Simulation(load_scenario(SCENARIOS / f"{name}.toml"))
        simulation.start()
        occupancy, problem, scenario = simulation.occupancy, simulation.problem, simulation.scenario
        line = np.array([problem.source, problem.target])
        rows = {key: [] for key in ("zones", "runs", "runs_ms", "paint_ms", "gap_ms", "numpy_ms", "at_ms",
                                    "check_ms")}
        for t in np.linspace(0.0, min(30.0, scenario.time_limit), args.samples):
            zone = zones(sense(scenario.obstacles, float(t)), config.replan_every, config.margin)
            reach_ms, reach = timed(lambda zone=zone: runs(zone, zone.rho + problem.radius + math.sqrt(2.0),
                                                             problem.shape))
            paint_ms, _ = timed(lambda reach=reach: paint(reach, problem.shape))
            gap_ms, _ = timed(lambda reach=reach: gap_bound(reach, problem.shape))
            at_ms, (free, _grown, _field) = timed(lambda zone=zone: occupancy.at(zone, problem.source))
            drawing.compiled = lambda: False   # the same grids by numpy alone
            numpy_ms, _ = timed(lambda zone=zone: occupancy.at(zone, problem.source))
            drawing.compiled = compiled
            check_ms, _ = timed(lambda free=free: keeps_clearance(free, line, problem.radius))
            values = (len(zone), len(reach[0]), reach_ms, paint_ms, gap_ms, numpy_ms, at_ms, check_ms)
            for key, value in zip(rows, values):
                rows[key].append(value)
        median = {key: statistics.median(values) for key, values in rows.items()}
        print(f"| {name} | {median['zones']:.0f} | {median['runs']:.0f} | {median['runs_ms']:.2f} | "
              f"{median['paint_ms']:.2f} | {median['gap_ms']:.2f} | {median['numpy_ms']:.2f} | "
              f"{median['at_ms']:.2f}, {max(rows['at_ms']):.2f} | "
              f"{median['check_ms']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
