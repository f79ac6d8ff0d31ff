"""The final-path choice (``engine/final.py``): the best kept path that passes the float64 check,
then the last generation's, then the seed path; a failing one is dropped, never repaired."""

import math

import numpy as np

from mnhs_taichi.engine.final import KEPT_PATHS, PathPool, final_path
from mnhs_taichi.geometry import path_length
from mnhs_taichi.sight import ReferenceSight


def straight(k: float) -> np.ndarray:
    return np.array([[1.5, 1.5], [10.5, 1.5 + k], [30.5, 1.5]])


def test_the_pool_keeps_the_best_distinct_paths_and_the_last_generation():
    pool = PathPool()
    pool.add(lambda p: straight(float(p)), np.array([5.0, 3.0, np.inf, 4.0]), np.array([1, 3, 0, 2]))
    # Kept best first; then the last generation's feasible ones in its ranking.
    assert [path[1, 1] for path in pool.candidates()] == [2.5, 4.5, 1.5, 2.5, 4.5, 1.5]
    pool.add(lambda p: straight(1.0), np.array([9.0]), np.array([0]))   # the same path again: kept once
    assert sum(np.array_equal(path, straight(1.0)) for _, path in pool.kept.values()) == 1
    for generation in range(10):   # many more distinct paths: the pool is pruned to its best
        pool.add(lambda p, g=generation: straight(10.0 + 20 * g + p), np.arange(KEPT_PATHS) + 10.0 * (generation + 1),
                 np.arange(KEPT_PATHS))
    assert len(pool.kept) <= 4 * KEPT_PATHS
    assert np.array_equal(next(iter(pool.candidates())), straight(1.0))   # still the best (3.0)
    pool.clear()
    assert list(pool.candidates()) == []


def test_the_first_candidate_the_check_passes_is_reported_and_refined():
    free = np.ones((10, 40), dtype=bool)
    sight = ReferenceSight(free)
    bad, good = straight(20.0), straight(2.0)   # the first leaves the map
    made = []

    def candidates():
        for path in (bad, good, straight(3.0)):
            made.append(path)
            yield path

    timings: dict = {}
    path, ea_length = final_path(sight, candidates(), [], tighten=True, timings=timings)
    assert ea_length == path_length(good) and len(made) == 2   # the third is never made
    assert path.tolist() == [[1.5, 1.5], [30.5, 1.5]] and timings["refine"] > 0 and timings["validate"] > 0


def test_the_seed_path_is_the_fallback_when_no_ea_path_passes():
    sight = ReferenceSight(np.ones((10, 40), dtype=bool))
    seed = straight(1.0)
    path, ea_length = final_path(sight, [straight(20.0)], [seed], tighten=False, timings={})
    assert math.isnan(ea_length) and np.array_equal(path, seed)
    path, ea_length = final_path(sight, [straight(20.0)], [straight(30.0)], tighten=False, timings={})
    assert path is None and math.isnan(ea_length)


def test_only_the_shortest_refined_candidate_is_polished_and_the_polish_s_answer_is_reported():
    free = np.ones((20, 40), dtype=bool)
    free[5:14, 15:25] = False   # a block across the straight line y = 10.5, nearer its bottom side
    sight = ReferenceSight(free)
    over = np.array([[1.5, 10.5], [14.5, 3.5], [25.5, 3.5], [38.5, 10.5]])     # the EA's: over the block
    under = np.array([[1.5, 10.5], [14.5, 15.5], [25.5, 15.5], [38.5, 10.5]])  # the seed path: under it
    handed, answers = [], []

    def polish(path, accept):
        assert accept(path)
        handed.append(path)
        answers.append(path.copy())
        return answers[-1]

    path, _ = final_path(sight, [over], [under], tighten=True, timings={}, polish=polish)
    assert len(handed) == 1 and path is answers[0]   # one polish, not one a candidate; its answer reported
    # The path handed over is the shorter of the two refined ones: the one under the block.
    refined_over, _ = final_path(sight, [over], [], tighten=True, timings={})
    assert (handed[0][:, 1] >= 10.5).all() and path_length(handed[0]) < path_length(refined_over)
    assert (refined_over[:, 1] <= 10.5).all()
