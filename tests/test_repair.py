"""The warm re-planner's repair (``sim/repair.py``): a blocked plan mended on the grid, checked against
the rectangle oracle's optimum and an independent grid Dijkstra's verdict on whether any way is left."""

import math

import numpy as np
import pytest
from references import octile_dijkstra

from mnhs_taichi import PlannerConfig, Problem, plan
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


def test_the_coarse_search_comes_first_and_the_fine_one_finds_a_narrower_gap(monkeypatch):
    import mnhs_taichi.sim.repair as repair_module

    shapes = []
    search = repair_module.mnhs_grid

    def spy(cells, *args, **kwargs):
        shapes.append(cells.shape)
        return search(cells, *args, **kwargs)

    monkeypatch.setattr(repair_module, "mnhs_grid", spy)
    free = wall_with_two_gaps()
    # The robot against the wall (its 4 x 4 coarse cell is not free), the straight way closed.
    problem = Problem.build(free, 0.0, (57, 25), (110, 40))
    closed = free.copy()
    closed[36:44, 58:62] = False
    mended = repair(problem.regridded(closed), np.vstack([problem.source, problem.target]))
    assert mended is not None and problem.regridded(closed).accepts(mended)
    assert np.array_equal(mended[0], problem.source) and np.array_equal(mended[-1], problem.target)
    optimum = any_angle_optimum(closed, problem.source, problem.target)
    # A coarse route keeps its waypoints at cell centres, up to 2 px off the walls it turns round:
    # on this 71 px way that costs some 10 % over the optimum, on a 1000 px map far less.
    assert optimum - 1e-9 <= path_length(mended) <= 1.15 * optimum
    assert len(shapes) == 1 and shapes[0][0] < free.shape[0] // 2   # one search, on the coarse grid
    # A gap 2 px wide, across two coarse cells: no coarse way, the fine search finds it.
    narrow = np.ones((80, 120), dtype=bool)
    narrow[:, 58:62] = False
    narrow[41:43, 58:62] = True
    problem = Problem.build(narrow, 0.0, (10, 40), (110, 40))
    shapes.clear()
    mended = repair(problem, np.vstack([problem.source, problem.target]))
    assert mended is not None and problem.accepts(mended)
    assert path_length(mended) <= OCTILE_OVER_EUCLID * any_angle_optimum(narrow, problem.source, problem.target)
    assert any(shape == (80, 120) or shape[0] > 40 for shape in shapes)   # a fine search ran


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


def test_the_grid_baseline_is_the_grid_optimum_pulled_taut():
    """The "grid" re-planner (a robot stack's global planner re-run every cycle): never longer than
    the independent grid Dijkstra's optimum, never shorter than the exact any-angle one, nearly as
    short as that on the whole, and None exactly when the grid has no way."""
    from mnhs_taichi.sim.replanners import Grid

    rng = np.random.default_rng(8)
    found = 0
    pulled, grid = [], []
    for _ in range(30):
        free = np.ones((40, 60), dtype=bool)
        for _ in range(6):
            x, y = rng.integers(5, 52), rng.integers(0, 34)
            free[y:y + rng.integers(3, 12), x:x + rng.integers(2, 6)] = False
        free[20, 2] = free[20, 57] = True
        problem = Problem.build(free, 0.0, (2, 20), (57, 20))
        path = Grid._search(problem)
        grid_cost = octile_dijkstra(problem.grown, (2, 20), (57, 20))
        if math.isinf(grid_cost):
            assert path is None
            continue
        found += 1
        assert path is not None and problem.accepts(path)
        optimum = plan(free, (2, 20), (57, 20), PlannerConfig(planner="exact")).length
        assert optimum - 1e-6 <= path_length(path) <= grid_cost + 1e-9
        pulled.append(path_length(path) / optimum)
        grid.append(grid_cost / optimum)
    assert found > 10 and np.mean(pulled) - 1 < 0.3 * (np.mean(grid) - 1)   # here 0.9 % against 3.5 %
    shut = np.ones((40, 60), dtype=bool)
    shut[:, 30] = False
    assert Grid._search(Problem.build(shut, 0.0, (2, 20), (57, 20))) is None


def greedy_taut(problem, points: np.ndarray) -> np.ndarray:
    """The string pull one kept point at a time: the farthest later point the kernel sees that the
    exact check confirms, else the next one."""
    from mnhs_taichi.geometry import validate_path
    from mnhs_taichi.sight import TaichiSight

    sight = TaichiSight.for_problem(problem)
    kept, anchor = [points[0]], 0
    while anchor < len(points) - 1:
        ahead = points[anchor + 1:]
        seen = np.flatnonzero(sight.segments(np.broadcast_to(points[anchor], ahead.shape), ahead))
        reach = anchor + 1
        for k in seen[::-1]:
            if k == 0 or validate_path(problem.grown, points[[anchor, anchor + 1 + k]]):
                reach = anchor + 1 + int(k)
                break
        kept.append(points[reach])
        anchor = reach
    return np.asarray(kept)


@pytest.mark.parametrize("refuse_first", [False, True])
def test_taut_is_the_greedy_pull_and_its_exact_check_is_obeyed(monkeypatch, refuse_first):
    """taut (the whole pull in one launch, its steps checked exactly at once) gives the greedy pull
    of the reference; when the exact check refuses a step of the launch's pull (forced here), the
    pull goes on one point at a time from there, and ends the same where that step was free."""
    import mnhs_taichi.sim.repair as repair_module

    free = wall_with_two_gaps()
    problem = Problem.build(free, 1.5, (10, 70), (110, 10))
    from mnhs_taichi.search.mnhs import mnhs_grid

    dense = mnhs_grid(problem.grown, (10, 70), (110, 10), alpha=1).path.astype(np.float64) + 0.5   # every cell
    refused = []
    if refuse_first:
        import mnhs_taichi.sight as sight_module   # where the pull's steps are checked exactly

        exact = sight_module.segments_blocked

        def refusing(grid, a, b):
            blocked = exact(grid, a, b)
            if not refused and len(blocked):
                refused.append(len(blocked))
                blocked = blocked.copy()
                blocked[0] = True   # the launch's first long step, refused
            return blocked

        monkeypatch.setattr(sight_module, "segments_blocked", refusing)
    pulled = repair_module.taut(problem, dense)
    assert np.array_equal(pulled, greedy_taut(problem, dense)) and len(pulled) < len(dense) / 3
    assert bool(refused) == refuse_first and problem.accepts(pulled)
