"""D* Lite (``search/incremental.py``, ``kernels/dstar.py``): after every change of the grid and
every move of the robot, its path costs what an independent Dijkstra on the grid as it is now says."""

import math

import numpy as np
import pytest
from references import octile_dijkstra

from mnhs_taichi import Problem
from mnhs_taichi.search.incremental import DStarLite

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def route_cost(cells: np.ndarray, free: np.ndarray) -> float:
    """The cost of an 8-connected route, each move checked: free cells, neighbours, no corner cut."""
    total = 0.0
    for (x0, y0), (x1, y1) in zip(cells[:-1], cells[1:]):
        dx, dy = x1 - x0, y1 - y0
        assert max(abs(dx), abs(dy)) == 1 and free[y0, x0] and free[y1, x1]
        if dx and dy:
            assert free[y0, x0 + dx] and free[y0 + dy, x0]
        total += math.sqrt(2.0) if dx and dy else 1.0
    return total


@pytest.mark.parametrize("seed", range(3))
def test_each_re_plan_is_the_grid_optimum_as_the_world_changes(seed):
    rng = np.random.default_rng(seed)
    found = none = 0
    for _ in range(8):
        free = rng.random((30, 40)) > 0.3
        goal, start = (38, 28), (1, 1)
        free[goal[1], goal[0]] = free[start[1], start[0]] = True
        search = DStarLite(free, goal)
        for _ in range(8):
            cells = search.plan(free, start)
            expected = octile_dijkstra(free, start, goal)
            if math.isinf(expected):
                assert cells is None
                none += 1
            else:
                assert cells is not None and tuple(cells[0]) == start and tuple(cells[-1]) == goal
                assert route_cost(cells, free) == pytest.approx(expected, abs=1e-9)
                found += 1
                if len(cells) > 3:
                    start = tuple(int(v) for v in cells[2])   # the robot moves on
            for x, y in rng.integers(0, (40, 30), (15, 2)):   # and the world changes
                if (x, y) != goal and (x, y) != start:
                    free[y, x] = not free[y, x]
    assert found > 20 and none > 0   # both answers well represented


def test_the_dstar_replanner_answers_a_pulled_checked_path():
    from mnhs_taichi.sim.config import SimConfig
    from mnhs_taichi.sim.replanners import make_replanner

    free = np.ones((40, 60), dtype=bool)
    free[5:40, 30] = False
    problem = Problem.build(free, 0.0, (2, 20), (57, 20))
    replanner = make_replanner("dstar", problem, SimConfig(), 0)
    first = replanner.first()
    assert first is not None and problem.accepts(first) and first[:, 1].min() < 5   # round the wall's top
    shut = free.copy()
    shut[:5, 30] = False
    assert replanner.again(problem.regridded(shut), first, None) is None
    assert problem.accepts(replanner.again(problem, first, None))   # open again
