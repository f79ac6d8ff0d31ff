"""The planning problem (``problem.py``): built once per map and radius, checked against brute-force
references for the grown grid, connectivity and the path check."""

import math

import numpy as np
import pytest
from conftest import reachable_cells

from mnhs_taichi import EndpointError, Planner, PlannerConfig, Problem
from mnhs_taichi.maps.grid import clearance


def blocks() -> np.ndarray:
    free = np.ones((40, 60), dtype=bool)
    free[10:30, 20:24] = False
    free[0:18, 40:43] = False
    return free


def grown_by_brute_force(free: np.ndarray, radius: float) -> np.ndarray:
    """A cell stays free when its square keeps ``radius`` from every obstacle square and the border."""
    height, width = free.shape
    blocked = [(x, y) for y in range(-1, height + 1) for x in range(-1, width + 1)
               if not (0 <= x < width and 0 <= y < height) or not free[y, x]]
    out = np.zeros_like(free)
    for y in range(height):
        for x in range(width):
            if free[y, x]:
                gap = min(math.hypot(max(abs(bx - x) - 1, 0), max(abs(by - y) - 1, 0)) for bx, by in blocked)
                out[y, x] = gap >= radius
    return out


def test_the_grown_grid_and_the_endpoints():
    free = blocks()
    problem = Problem.build(free, 2.5, (3, 20), (55, 20))
    assert np.array_equal(problem.grown, grown_by_brute_force(free, 2.5))
    assert np.array_equal(problem.free, free) and problem.radius == 2.5
    assert problem.start == (3, 20) and problem.source.tolist() == [3.5, 20.5]
    assert problem.reachable == ((55, 20) in reachable_cells(problem.grown, (3, 20))) is True
    assert np.array_equal(problem.clearance, clearance(problem.grown))


def test_an_endpoint_inside_the_radius_is_refused():
    with pytest.raises(EndpointError, match="within the robot radius"):
        Problem.build(blocks(), 3.0, (18, 20), (55, 20))


def test_accepts_is_the_exact_check_with_the_radius():
    problem = Problem.build(blocks(), 2.0, (3, 20), (55, 20))
    around = np.array([[3.5, 20.5], [17.0, 33.0], [27.0, 33.0], [55.5, 20.5]])
    through = np.array([[3.5, 20.5], [55.5, 20.5]])
    assert problem.accepts(around)
    assert not problem.accepts(through)
    # 1.5 px under the wall's bottom edge: clear of it, but not by the 2 px radius.
    grazing = np.array([[3.5, 20.5], [19.0, 31.5], [25.0, 31.5], [55.5, 20.5]])
    assert Problem.build(blocks(), 0.0, (3, 20), (55, 20)).accepts(grazing) and not problem.accepts(grazing)


def test_a_new_grid_and_a_moved_start_keep_what_stays_and_answer_reachability_again():
    problem = Problem.build(blocks(), 1.0, (3, 20), (55, 20))
    wall = blocks()
    wall[:, 30:32] = False
    closed = problem.regridded(wall)
    assert not closed.reachable and np.array_equal(closed.grown, grown_by_brute_force(wall, 1.0))
    moved = problem.moved((45.25, 30.75))
    assert moved.start == (45, 30) and moved.source.tolist() == [45.25, 30.75] and moved.grown is problem.grown
    with pytest.raises(EndpointError, match="off the map"):
        problem.moved((60.0, 3.0))
    with pytest.raises(ValueError, match="map's shape"):
        problem.regridded(wall[:, :10])


def test_a_planner_takes_a_problem_for_its_own_radius_only():
    problem = Problem.build(blocks(), 1.0, (3, 20), (55, 20))
    result = Planner(problem, config=PlannerConfig(radius=1.0, generations=3, population=10)).run()
    assert result.feasible and problem.accepts(result.path)
    with pytest.raises(ValueError, match="radius"):
        Planner(problem, config=PlannerConfig(radius=2.0))
