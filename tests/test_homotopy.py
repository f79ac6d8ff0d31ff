"""The homotopy check (``homotopy.py``) on hand-made maps whose classes are known by construction."""

import numpy as np
import pytest

from mnhs_taichi.geometry.homotopy import obstacle_points, same_class, winding


@pytest.fixture
def block() -> np.ndarray:
    free = np.ones((100, 100), bool)
    free[40:60, 40:60] = False
    return free


S, G = (10.5, 50.5), (90.5, 50.5)


def test_above_and_below_a_block_are_two_classes(block):
    above = np.array([S, (30, 30), (70, 30), G])
    below = np.array([S, (30, 70), (70, 70), G])
    assert not same_class(above, below, block)
    assert not same_class(below, above, block)


def test_two_routes_on_the_same_side_are_one_class(block):
    high = np.array([S, (30, 30), (70, 30), G])
    higher = np.array([S, (20, 5), (50, 2), (95, 20), G])
    assert same_class(high, higher, block)
    assert same_class(high, high, block)


def test_a_route_that_circles_the_block_once_more_is_another_class(block):
    direct = np.array([S, (30, 30), (70, 30), G])
    circling = np.array([S, (30, 30), (70, 30), (70, 70), (30, 70), (30, 30), (70, 30), G])
    assert not same_class(direct, circling, block)


def test_cells_touching_at_a_corner_are_one_obstacle_and_a_border_wall_none():
    free = np.ones((50, 50), bool)
    free[10:20, 10:20] = False
    free[20:30, 20:30] = False           # touches the first block at the corner point (20, 20) only
    free[35:40, 0:5] = False             # on the border: no loop inside the map goes round it
    assert len(obstacle_points(free)) == 1
    free[20:22, 20:30] = True            # the second block moved off the corner: two obstacles
    free[20:30, 20:22] = True
    assert len(obstacle_points(free)) == 2


def test_winding_numbers_of_a_square():
    square = np.array([(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)])
    points = np.array([(5.0, 5.0), (15.0, 5.0), (5.0, -3.0)])
    assert winding(square, points).tolist() == [1, 0, 0]
    assert winding(square[::-1], points).tolist() == [-1, 0, 0]
    twice = np.concatenate([square, square])
    assert winding(twice, points).tolist() == [2, 0, 0]


def test_paths_with_other_endpoints_are_refused(block):
    with pytest.raises(ValueError, match="endpoints"):
        same_class(np.array([S, G]), np.array([S, (90.5, 10.5)]), block)
