"""Refinement (``engine/refine.py``): a free path pulled taut, never through a corner, against the
rectangle oracle's exact optimum."""

import numpy as np
import pytest

from mnhs_taichi.engine.refine import refine, shortcut
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.sight import TaichiSight, confirmed_chain


def rooms() -> np.ndarray:
    free = np.ones((100, 160), dtype=bool)
    free[20:80, 40:50] = False
    free[0:60, 100:110] = False
    return free


def test_a_zigzag_is_pulled_taut_to_the_exact_optimum(taichi_cpu):
    free = rooms()
    start, goal = np.array([10.5, 50.5]), np.array([150.5, 50.5])
    zigzag = np.array([start, [30.0, 90.0], [45.0, 95.0], [60.0, 85.0], [80.0, 70.0], [95.0, 75.0],
                       [105.0, 80.0], [120.0, 65.0], [140.0, 60.0], goal])
    assert validate_path(free, zigzag)
    optimum = any_angle_optimum(free, start, goal)
    tight = refine(TaichiSight(free), zigzag, accept=lambda p: validate_path(free, p))
    assert validate_path(free, tight) and np.array_equal(tight[[0, -1]], [start, goal])
    assert path_length(tight) < path_length(zigzag) - 10.0
    assert optimum * (1 - 1e-9) <= path_length(tight) <= optimum * (1 + 1e-5)


def test_shortcut_joins_each_point_to_the_farthest_in_sight(taichi_cpu):
    free = np.ones((50, 50), dtype=bool)
    line = np.stack([np.linspace(5.5, 44.5, 12), np.full(12, 25.5)], axis=1)
    assert shortcut(TaichiSight(free), line).tolist() == [[5.5, 25.5], [44.5, 25.5]]


@pytest.mark.parametrize("points", [2, 1])
def test_a_path_of_its_two_ends_or_fewer_is_left_alone(taichi_cpu, points):
    path = np.array([[5.5, 5.5], [20.5, 7.5]])[:points]
    assert np.array_equal(refine(TaichiSight(np.ones((30, 30), bool)), path), path)


class _Windows:
    """``sight``'s answers without its one-launch ``farthest_chain``: the shortcut asks in windows."""

    def __init__(self, sight):
        self.free, self.pairs, self.segments = sight.free, sight.pairs, sight.segments


class _Lenient(_Windows):
    """A kernel that answers for a grid with fewer obstacles than ``free``, which float64 checks."""

    def __init__(self, free, sight):
        super().__init__(sight)
        self.free, self.farthest_chain = free, sight.farthest_chain


@pytest.mark.parametrize("density", [0.1, 0.3])
def test_the_one_launch_shortcut_is_the_windowed_one(taichi_cpu, density):
    """``shortcut`` from ``farthest_chain`` against the same walk asked in windows, on grid paths
    of random maps: the same waypoints. Then with a kernel that sees through a few obstacles (the
    float64 check refuses those skips), so the windows take over where the chain went wrong."""
    from mnhs_taichi.search.mnhs import mnhs_grid

    rng = np.random.default_rng(int(density * 10))
    free = rng.random((60, 90)) >= density
    free[:, :2] = free[:, -2:] = True
    found = mnhs_grid(free, (0, 0), (89, 59), alpha=1)
    assert found.found
    path = np.asarray(found.path, dtype=np.float64) + 0.5
    sight = TaichiSight(free)
    for lookahead in (128, 5):
        assert np.array_equal(shortcut(sight, path, lookahead), shortcut(_Windows(sight), path, lookahead))
    lenient = _Lenient(free, TaichiSight(free | (rng.random(free.shape) < 0.5)))
    assert confirmed_chain(lenient, path, 128)[1] < len(path) - 1   # the chain has a skip float64 refuses
    tight = shortcut(lenient, path)
    assert np.array_equal(tight, shortcut(_Windows(lenient), path)) and validate_path(free, tight)
