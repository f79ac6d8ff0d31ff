"""The EA's operators, each against the law it should obey."""

import numpy as np
import pytest

from mnhs_taichi.engine import ea


@pytest.fixture
def frame():
    return ea.Frame.between((20.5, 30.5), (700.5, 420.5), (800, 500))


def test_frame_round_trip_axes_and_bounds(frame):
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, [800, 500], (50, 2))
    np.testing.assert_allclose(frame.to_map(frame.to_frame(xy)), xy, atol=1e-9)
    goal = frame.to_frame(np.array([700.5, 420.5]))
    assert goal[0] == pytest.approx(np.hypot(680, 390)) and goal[1] == pytest.approx(0, abs=1e-9)
    corners = frame.to_frame(np.array([[0, 0], [800, 0], [0, 500], [800, 500]], float))
    assert np.allclose(corners.min(0), frame.lower) and np.allclose(corners.max(0), frame.upper)


def test_repair_moves_points_onto_the_map_and_sorts_them(frame):
    rng = np.random.default_rng(1)
    raw = rng.uniform(frame.lower - 100, frame.upper + 100, (40, 6, 2))
    fixed = ea.repair(frame, raw)
    xy = frame.to_map(fixed)
    assert (xy >= 0.5 - 1e-9).all() and (xy[..., 0] <= 799.5 + 1e-9).all() and (xy[..., 1] <= 499.5 + 1e-9).all()
    assert (np.diff(fixed[..., 0], axis=1) >= 0).all()
    inside = ea.repair(frame, fixed)
    np.testing.assert_allclose(inside, fixed, atol=1e-9)


def test_rank_scaling_is_inverse_square_root_summing_to_parents():
    e = ea.rank_scaling(np.array([3, 1, 2, 4]), n_parents=10)
    assert e.sum() == pytest.approx(10)
    assert e[1] / e[0] == pytest.approx(np.sqrt(3)) and e[1] / e[3] == pytest.approx(2)


def test_stochastic_universal_sampling_counts():
    rng = np.random.default_rng(2)
    expectation = ea.rank_scaling(np.arange(1, 21), n_parents=37)
    totals = np.zeros(20)
    shuffled = 0
    for _ in range(3000):
        parents = ea.stochastic_universal(expectation, 37, rng)
        counts = np.bincount(parents, minlength=20)
        assert ((counts == np.floor(expectation)) | (counts == np.ceil(expectation))).all()
        totals += counts
        shuffled += not (np.diff(parents) >= 0).all()
    np.testing.assert_allclose(totals / 3000, expectation, atol=0.03)
    assert shuffled > 2900


def test_scattered_crossover_takes_whole_points_from_either_parent():
    rng = np.random.default_rng(3)
    first = rng.normal(size=(4000, 5, 2))
    second = rng.normal(size=(4000, 5, 2))
    child = ea.scattered_crossover(first, second, rng)
    from_first = (child == first).all(-1)
    from_second = (child == second).all(-1)
    assert (from_first ^ from_second).all()
    assert from_first.mean() == pytest.approx(0.5, abs=0.01)


def test_gaussian_mutation_scale_and_at_least_one_point_moved():
    rng = np.random.default_rng(4)
    parents = rng.uniform(0, 100, (5000, 5, 2))
    sigma = np.array([3.0, 7.0])
    child = ea.gaussian_mutation(parents, sigma, rng)
    moved = (child != parents).any(-1)
    assert moved.any(axis=1).all()
    assert moved.mean() == pytest.approx(0.5 + 0.5 / 5, abs=0.01)
    step = (child - parents)[moved]
    np.testing.assert_allclose(step.std(axis=0), sigma, rtol=0.03)
    np.testing.assert_allclose(step.mean(axis=0), 0, atol=0.15)


def test_mutation_scale_follows_the_rate_and_shrinks(frame):
    np.testing.assert_allclose(ea.mutation_sigma(frame, 0.06, 0, 100), 0.06 * frame.extent)
    np.testing.assert_allclose(ea.mutation_sigma(frame, 0.06, 50, 100), 0.03 * frame.extent)
    assert (ea.mutation_sigma(frame, 0.06, 100, 100) == 0).all()


def test_breeding_split_matches_matlab_conventions():
    b = ea.Breeding(size=125, elite=2, crossover=0.78)
    assert (b.n_crossover, b.n_mutation, b.n_parents) == (96, 27, 219)


def test_next_generation_keeps_elites_size_and_order(frame):
    rng = np.random.default_rng(5)
    population = ea.random_population(frame, 30, 5, rng)
    order = rng.permutation(30)
    breeding = ea.Breeding(size=30, elite=3, crossover=0.7)
    sigma = ea.mutation_sigma(frame, 0.06, 1, 10)
    new = ea.next_generation(population, order, breeding, sigma, frame, rng)
    assert new.shape == population.shape
    np.testing.assert_array_equal(new[:3], population[order[:3]])
    assert (np.diff(new[..., 0], axis=1) >= -1e-12).all()


def test_operators_are_reproducible_from_the_generator(frame):
    def run(seed):
        rng = np.random.default_rng(seed)
        population = ea.random_population(frame, 20, 4, rng)
        breeding = ea.Breeding(size=20, elite=2, crossover=0.78)
        for g in range(5):
            population = ea.next_generation(population, np.arange(20), breeding,
                                            ea.mutation_sigma(frame, 0.06, g, 5), frame, rng)
        return population

    np.testing.assert_array_equal(run(8), run(8))
    assert not np.array_equal(run(8), run(9))
