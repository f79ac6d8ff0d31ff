"""The early stop (``PlannerConfig.stall``): a run with one graph per individual ends once its best
path has not got shorter in ``stall`` generations, says so, and runs on after ``extend``."""

import math

import numpy as np
import pytest
from maps_fixture import paper_map

from mnhs_taichi import Planner, PlannerConfig
from mnhs_taichi.engine.strategies import stalled
from mnhs_taichi.events import GenerationRecord

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def history(bests) -> list:
    return [GenerationRecord(k, b, b, 1.0, 0.0, 0.0, 0.0) for k, b in enumerate(bests)]


def test_the_rule_against_the_best_lengths_by_hand():
    assert not stalled(history([9.0, 8.0, 7.0, 6.0]), 2)          # still getting shorter
    assert stalled(history([9.0, 8.0, 8.0, 8.0]), 2)              # 8.0 for the last two
    assert not stalled(history([9.0, 8.0, 8.0]), 2)               # not yet two generations after 8.0
    assert not stalled(history([9.0, 9.0, 9.0 - 1e-6]), 2)        # shorter by more than 1e-9 of it
    assert stalled(history([9.0, 9.0, 9.0 * (1 - 1e-10)]), 2)     # by less: no gain
    assert not stalled(history([math.nan] * 5), 2)                # no path yet: go on looking
    assert not stalled(history([5.0] * 50), 0)                    # 0: every generation runs


def test_a_run_stops_once_its_best_stalls_and_extend_runs_it_on():
    free = paper_map("complex_1")[::10, ::10].copy()
    config = PlannerConfig(population=24, generations=200, stall=5, legs=False)
    planner = Planner(free, config=config, rng=3)
    result = planner.run()
    ran = len(result.history)
    assert ran < 200 and planner.done
    bests = [h.best for h in result.history]
    assert bests[-1] == bests[-6] and all(not b < bests[-1] for b in bests[-6:])   # the stall it stopped on
    assert any(note.startswith(f"stopped at generation {ran}") for note in result.notes)
    everything = Planner(free, config=PlannerConfig(population=24, generations=ran, stall=0, legs=False), rng=3).run()
    assert [h.best for h in everything.history] == bests   # the same generations, the same seed
    np.testing.assert_array_equal(everything.path, result.path)
    planner.extend(3)
    assert not planner.done
    planner.run()
    assert len(planner.history) > ran   # the count starts again after extend
