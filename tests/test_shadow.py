"""The benchmark's shadow check (``benchmarks/dynamic.py``: ``watch`` keeps warm re-plans, ``shadow``
plans each again from scratch after the run): what it keeps is what the warm engine was asked and
answered, and its counts agree with an independent answer to "is there a way", a breadth-first
search of each kept problem's grown grid."""

import importlib.util

import numpy as np
import pytest
from conftest import PROJECT, reachable_cells

DOOR = """
map = "{map}"
start = [10, 40]
goal = [149, 40]

[robot]
radius = 2.0
speed = 60.0

[sim]
dt = 0.05
time_limit = 8.0
seed = 0

[[obstacles]]
shape = "box"
size = [6, 30]
path = [[80, 40], [80, 110]]
speed = 30.0
"""


def dynamic_benchmark():
    spec = importlib.util.spec_from_file_location("dynamic", PROJECT / "benchmarks" / "dynamic.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_the_shadow_check_counts_what_scratch_and_warm_found(taichi_cpu, tmp_path):
    import cv2

    from mnhs_taichi.sim import Simulation, load_scenario

    image = np.full((80, 160), 255, np.uint8)
    image[:, 78:82] = 0
    image[25:55, 78:82] = 255   # a gap in a wall, which a sliding door shuts and opens
    cv2.imwrite(str(tmp_path / "door.png"), image)
    (tmp_path / "door.toml").write_text(DOOR.format(map="door.png"))
    bench = dynamic_benchmark()
    simulation = Simulation(load_scenario(tmp_path / "door.toml"), replanner="warm", seed=0)
    samples = bench.watch(simulation, 1)   # the first re-plans: the door shut at first, then opening
    result = simulation.run()
    assert result.reached and result.contacts == []
    assert len(samples) == min(bench.SHADOW_MOST, len(result.replan_ms))
    counts = bench.shadow(simulation, samples, seed=0)
    assert counts["sampled"] == len(samples)
    ways = [tuple(problem.goal) in reachable_cells(problem.grown, problem.start) for problem, *_ in samples]
    assert True in ways and False in ways   # both cases are sampled
    # Scratch and warm each find a path exactly where the grid has a way (here a straight gap).
    assert counts["scratch_found"] == sum(ways)
    assert [warm for *_, warm in samples] == ways
    assert counts["warm_found_where_scratch_did"] == sum(ways) and counts["warm_found_where_scratch_did_not"] == 0
