"""The warm re-planner's repair (``sim/repair.py``): a blocked plan mended on the grid, checked against
the rectangle oracle's optimum and an independent grid Dijkstra's verdict on whether any way is left."""

import math

import numpy as np
import pytest
from references import octile_dijkstra

from mnhs_taichi import PlannerConfig, Problem
from mnhs_taichi.geometry import path_length
from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.sim.config import SimConfig
from mnhs_taichi.sim.repair import repair
from mnhs_taichi.sim.replanners import Warm
from mnhs_taichi.sim.world import Sensed

pytestmark = pytest.mark.usefixtures("taichi_cpu")
OCTILE_OVER_EUCLID = 2 / math.sqrt(2 + math.sqrt(2))   # 1.0824: the most a grid path exceeds a straight one


def wall_with_two_gaps() -> np.ndarray:
    """120 x 80, a wall at x = 58..61 with gaps at y = 36..43 (on the straight line) and 6..13."""
    free = np.ones((80, 120), dtype=bool)
    free[:, 58:62] = False
    free[36:44, 58:62] = True
    free[6:14, 58:62] = True
    return free


def test_a_plan_through_a_closed_gap_is_mended_through_the_other():
    free = wall_with_two_gaps()
    problem = Problem.build(free, 0.0, (10, 40), (110, 40))
    plan = np.vstack([problem.source, problem.target])
    assert problem.accepts(plan)
    closed = free.copy()
    closed[36:44, 58:62] = False   # a zone closing the straight line's gap
    mended = repair(problem.regridded(closed), plan)
    assert mended is not None and problem.regridded(closed).accepts(mended)
    assert np.array_equal(mended[0], problem.source) and np.array_equal(mended[-1], problem.target)
    optimum = any_angle_optimum(closed, problem.source, problem.target)
    assert optimum - 1e-9 <= path_length(mended) <= OCTILE_OVER_EUCLID * optimum
    assert mended[:, 1].min() < 14   # through the upper gap


def test_a_free_plan_is_kept_and_no_way_left_is_none():
    free = wall_with_two_gaps()
    problem = Problem.build(free, 0.0, (10, 40), (110, 40))
    plan = np.vstack([problem.source, problem.target])
    assert np.array_equal(repair(problem, plan), plan)
    shut = free.copy()
    shut[:, 55:65] = False
    assert math.isinf(octile_dijkstra(shut, (10, 40), (110, 40)))
    assert repair(problem.regridded(shut), plan) is None


def test_the_repair_finds_a_way_whenever_the_grid_has_one():
    rng = np.random.default_rng(4)
    found = missing = 0
    for _ in range(40):
        free = rng.random((40, 60)) >= 0.4
        free[20, 2] = free[20, 57] = True
        problem = Problem.build(free, 0.0, (2, 20), (57, 20))
        plan = np.vstack([problem.source, problem.target])
        mended = repair(problem, plan)
        if math.isinf(octile_dijkstra(problem.grown, (2, 20), (57, 20))):
            assert mended is None
            missing += 1
        else:
            assert mended is not None and problem.accepts(mended)
            found += 1
    assert found > 5 and missing > 5   # both answers well represented


def test_the_warm_replanner_answers_with_the_repair_when_its_ea_has_nothing():
    free = wall_with_two_gaps()
    config = SimConfig(planner=PlannerConfig(population=12, generations=3, legs=False), warm_generations=1)
    problem = Problem.build(free, 0.0, (10, 40), (110, 40))
    warm = Warm(problem, config, seed=0)
    plan = warm.first()
    assert plan is not None
    closed = free.copy()
    closed[34:46, 50:70] = False
    moved = problem.regridded(closed)
    zone = Sensed(centre=np.array([[60.0, 40.0]]), velocity=np.zeros((1, 2)), half=np.array([[10.0, 6.0]]),
                  rho=np.zeros(1), speed=np.zeros(1))
    again = warm.again(moved, plan, zone)
    assert again is not None and moved.accepts(again) and again[:, 1].min() < 14
