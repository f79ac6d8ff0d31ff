"""The golden set of the house redesign: what today's code answers on a fixed list of problems, so
that a change of layout can be shown to keep every behaviour (``test_golden.py``).

    python tests/golden.py            # rewrite tests/data/golden.json from the current code

Every value is stored as Python writes a float (``repr``), so the comparison is bit for bit. A
scenario's re-plan latencies are wall-clock figures and are left out; its trajectory is kept as a
SHA-256 of its float64 bytes, its endpoints and its length.
"""

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

PROJECT = Path(__file__).resolve().parents[1]
DATA = PROJECT / "tests" / "data"
GOLDEN = DATA / "golden.json"

PAPER_MAPS = ("maze", "no_obstacle", "one_obstacle", "far_gap", "switchback", "complex_1", "complex_2")
# (map, k): the k-th row of that map in exact_optima.json
MOVING_AI_ROWS = (("32room_000.map", 0), ("32room_000.map", 1), ("8room_000.map", 0), ("8room_000.map", 1),
                  ("Berlin_0_256.map", 0), ("den312d.map", 0), ("den312d.map", 4), ("maze512-4-0.map", 0),
                  ("random512-10-0.map", 0), ("random512-25-0.map", 0))
SEARCH_PLANNERS = (("exact", "maze"), ("exact", "one_obstacle"), ("mnhs", "maze"), ("mnhs", "one_obstacle"))
SCENARIOS = ("berlin", "crossing", "crowd", "door")


def _floats(array) -> list:
    return np.asarray(array, dtype=np.float64).tolist()


def _plan_case(grid_map, start, goal, config) -> dict:
    from mnhs_taichi import plan

    result = plan(grid_map, start, goal, config, seed=0)
    return {"status": result.status.value, "length": result.length, "ea_length": result.ea_length,
            "beta": result.beta, "legs": result.legs, "expanded": result.expanded, "notes": result.notes,
            "generations": len(result.history), "best": [r.best for r in result.history],
            "path": _floats(result.path)}


def _rows(movingai: Path):
    optima = json.loads((movingai / "exact_optima.json").read_text())
    by_map: dict = {}
    for row in optima:
        by_map.setdefault(row["map"], []).append(row)
    for name, k in MOVING_AI_ROWS:
        yield by_map[name][k]


def plan_cases():
    """(key, thunk) of every planning case."""
    from mnhs_taichi import PlannerConfig, load_map

    maps = PROJECT / "maps"
    for name in PAPER_MAPS:
        yield f"paper/{name}", lambda name=name: _plan_case(load_map(maps / f"{name}.png"), None, None,
                                                            PlannerConfig())
    for planner, name in SEARCH_PLANNERS:
        yield f"{planner}/{name}", lambda planner=planner, name=name: _plan_case(
            load_map(maps / f"{name}.png"), None, None, PlannerConfig(planner=planner))
    yield "paper/one_obstacle radius 6", lambda: _plan_case(load_map(maps / "one_obstacle.png"), None, None,
                                                            PlannerConfig(radius=6.0))
    movingai = DATA / "movingai"
    for row in _rows(movingai):
        key = f"movingai/{row['map']}/{row['scen_index']}"
        yield key, lambda row=row: _plan_case(load_map(movingai / row["map"]), tuple(row["start"]),
                                              tuple(row["goal"]), PlannerConfig())


def scenario_case(name: str) -> dict:
    from mnhs_taichi.sim.scenario import load_scenario
    from mnhs_taichi.sim import simulate
    from mnhs_taichi import load_map

    scenario = load_scenario(PROJECT / "maps" / "scenarios" / f"{name}.toml")
    grid_map = load_map(scenario.map_path(PROJECT / "maps"))
    metrics = simulate(scenario, grid_map).metrics()
    trajectory = np.asarray(metrics.pop("trajectory"), dtype=np.float64)
    for timing in ("replan_ms", "first_plan_ms", "real_time_factor"):
        metrics.pop(timing)
    metrics.pop("collision_check")   # added after the set was recorded; "complete" on every run here
    metrics["trajectory"] = {"rows": len(trajectory), "first": _floats(trajectory[0]),
                             "last": _floats(trajectory[-1]),
                             "sha256": hashlib.sha256(trajectory.tobytes()).hexdigest()}
    return metrics


def cases():
    yield from plan_cases()
    for name in SCENARIOS:
        yield f"scenario/{name}", lambda name=name: scenario_case(name)


def main() -> int:
    import time

    import mnhs_taichi

    mnhs_taichi.init("cpu")
    out = {}
    for key, thunk in cases():
        t0 = time.perf_counter()
        out[key] = thunk()
        print(f"{key}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    GOLDEN.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
