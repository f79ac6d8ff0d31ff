"""Seeding (``engine/seeding.py``): the coarse grid, the seed path, the one beta rule and the first
population, against brute force and the exact planner."""

import math

import numpy as np
import pytest
from maps_fixture import paper_map

from mnhs_taichi import PlannerConfig, plan
from mnhs_taichi.engine import ea
from mnhs_taichi.engine.seeding import first_population, seed_path, waypoints
from mnhs_taichi.maps.grid import coarse_grid
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.sight import ReferenceSight, TaichiSight


def test_a_coarse_cell_is_free_only_when_all_its_pixels_are():
    rng = np.random.default_rng(2)
    free = rng.random((23, 31)) >= 0.05
    for factor in (1, 2, 3, 4):
        coarse = coarse_grid(free, factor)
        assert coarse.shape == (math.ceil(23 / factor), math.ceil(31 / factor))
        for y, x in np.ndindex(coarse.shape):
            block = free[y * factor:(y + 1) * factor, x * factor:(x + 1) * factor]
            full = block.shape == (factor, factor)
            assert coarse[y, x] == (full and block.all())


def test_the_seed_path_through_the_maze_is_free_and_no_shorter_than_the_optimum(taichi_cpu):
    free = paper_map("maze")
    start, goal = np.array([20.5, 20.5]), np.array([979.5, 979.5])
    seeded = seed_path(TaichiSight(free), start, goal)
    assert seeded is not None and validate_path(free, seeded.points)
    assert np.array_equal(seeded.points[[0, -1]], [start, goal])
    optimum = plan(free, (20, 20), (979, 979), PlannerConfig(planner="exact")).length
    assert optimum <= path_length(seeded.points) <= 1.1 * optimum
    assert len(seeded.waypoints) >= 20   # a maze route turns at every corridor
    # The grid route it was pulled from: free coarse cells, each a 16-connected move from the last,
    # from a coarse cell whose centre the start sees to one the goal sees.
    coarse, cells, k = coarse_grid(free, seeded.factor), seeded.cells, seeded.factor
    assert coarse[cells[:, 1], cells[:, 0]].all()
    assert validate_path(free, np.array([start, (cells[0] + 0.5) * k]))
    assert validate_path(free, np.array([(cells[-1] + 0.5) * k, goal]))
    steps = {tuple(sorted(np.abs(d))) for d in np.diff(cells, axis=0)}
    assert steps <= {(0, 1), (1, 1), (1, 2)}


@pytest.mark.parametrize("turns, legs, expected", [(3, True, (5, False)), (5, True, (5, False)), (29, True, (37, True)),
                                                   (29, False, (37, False)), (1440, False, (64, False))])
def test_one_beta_rule(turns, legs, expected):
    beta, leg_wise, note = waypoints(PlannerConfig(legs=legs), turns)
    assert (beta, leg_wise) == expected
    assert (note is None) == (beta == 5 or leg_wise)


def test_the_first_population_seeds_its_share_from_the_seed_path():
    config = PlannerConfig(population=20, seed_fraction=0.25, beta=6)
    frame = ea.Frame.between(np.array([5.0, 5.0]), np.array([95.0, 95.0]), (100, 100))
    polyline = np.array([[5.0, 5.0], [50.0, 10.0], [90.0, 50.0], [95.0, 95.0]])
    population = first_population(frame, config, 6, polyline, np.random.default_rng(0))
    assert population.shape == (20, 6, 2)
    first = frame.to_map(population[:1])[0]
    # The first seeded individual holds the seed's turning points exactly; 5 of 20 are seeded.
    assert all(np.min(np.hypot(*(first - turn).T)) < 1e-9 for turn in polyline[1:-1])
    # The seeded ones lie on the polyline up to their jitter (2 px); the random ones do not.
    off = [max(to_polyline(q, polyline) for q in frame.to_map(population[k:k + 1])[0]) for k in range(20)]
    assert all(d < 10.0 for d in off[:5]) and sum(d < 10.0 for d in off[5:]) <= 1


def to_polyline(q: np.ndarray, polyline: np.ndarray) -> float:
    a, b = polyline[:-1], polyline[1:]
    t = np.clip(np.einsum("ij,ij->i", q - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * (b - a) - q).T)))


def test_the_reference_backend_gives_the_same_seed(taichi_cpu):
    free = paper_map("switchback")
    start, goal = np.array([20.5, 20.5]), np.array([979.5, 979.5])
    assert np.array_equal(seed_path(TaichiSight(free), start, goal).points,
                          seed_path(ReferenceSight(free), start, goal).points)
