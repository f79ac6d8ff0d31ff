"""The float64 line-of-sight reference, robot-radius inflation and start/goal resolution."""

import math

import numpy as np
import pytest
from conftest import random_grid, reachable_cells

from mnhs_taichi.geometry import (
    keeps_clearance,
    path_clearance,
    path_length,
    segment_blocked,
    segments_blocked,
    validate_path,
)
from mnhs_taichi.geometry import lines
from mnhs_taichi.geometry.polyline import nearest_segment, nearest_segments
from mnhs_taichi.maps.grid import EndpointError, clearance, inflate, resolve_endpoints


def grid(text: str) -> np.ndarray:
    """'#' = obstacle, '.' = free; rows top to bottom."""
    return np.array([[ch == "." for ch in row] for row in text.split()], dtype=bool)


DIAGONAL = grid("""
....
.#..
..#.
....
""")  # obstacles at cells (x=1, y=1) and (x=2, y=2): they share the corner point (2, 2)


def test_corner_of_two_diagonal_obstacles_is_blocked():
    assert segment_blocked(DIAGONAL, (1.5, 2.5), (2.5, 1.5))     # through the shared corner (2, 2)
    assert segment_blocked(DIAGONAL, (1.0 + 1e-9, 3.0 - 1e-9), (3.0 - 1e-9, 1.0 + 1e-9))
    assert not segment_blocked(DIAGONAL, (0.5, 3.5), (3.5, 3.5))  # below both


def test_diagonal_along_free_cells_touching_only_free_corners():
    free = grid("""
    ...
    ...
    ...
    """)
    assert not segment_blocked(free, (0.5, 0.5), (2.5, 2.5))
    assert not segment_blocked(free, (0.2, 0.7), (2.9, 2.1))


def test_along_an_obstacle_edge_touches_it():
    free = grid("""
    ....
    .##.
    ....
    """)
    assert segment_blocked(free, (0.5, 1.0), (3.5, 1.0))        # along the top edge y = 1
    assert segment_blocked(free, (1.0, 0.5), (1.0, 2.5))        # along the left edge x = 1
    assert not segment_blocked(free, (0.5, 0.999), (3.5, 0.999))  # 1e-3 above it
    assert not segment_blocked(free, (0.5, 0.5), (3.5, 0.5))


def test_along_a_grid_line_between_two_obstacle_cells():
    free = grid("""
    ....
    .#..
    .#..
    ....
    """)
    # x = 2 is the right edge of the obstacle column: touching, so blocked.
    assert segment_blocked(free, (2.0, 0.5), (2.0, 3.5))
    # the line y = 2 between the two obstacle cells lies on both their edges.
    assert segment_blocked(free, (0.5, 2.0), (3.5, 2.0))
    assert not segment_blocked(free, (2.5, 0.5), (2.5, 3.5))


def test_leaving_the_map_is_blocked():
    free = np.ones((3, 3), dtype=bool)
    assert segment_blocked(free, (0.5, 0.5), (3.5, 0.5))
    assert segment_blocked(free, (0.5, 0.5), (-0.1, 2.0))
    assert segment_blocked(free, (0.0, 1.0), (2.0, 1.0))         # starts on the border
    assert segment_blocked(free, (0.5, 3.0), (2.5, 3.0))         # along the bottom border
    assert not segment_blocked(free, (0.001, 0.001), (2.999, 2.999))


def test_zero_length_segments():
    free = grid("""
    .#
    ..
    """)
    assert not segment_blocked(free, (0.5, 0.5), (0.5, 0.5))
    assert segment_blocked(free, (1.5, 0.5), (1.5, 0.5))
    assert segment_blocked(free, (1.0, 1.0), (1.0, 1.0))         # a lattice point touching the obstacle
    assert not segment_blocked(free, (0.5, 1.5), (0.5, 1.5))


def test_steep_and_shallow_segments_are_symmetric():
    rng = np.random.default_rng(3)
    free = random_grid(rng, (30, 30), 0.2)
    a = rng.uniform(0, 30, (400, 2))
    b = rng.uniform(0, 30, (400, 2))
    forward = segments_blocked(free, a, b)
    np.testing.assert_array_equal(forward, segments_blocked(free, b, a))
    np.testing.assert_array_equal(forward, segments_blocked(free.T, a[:, ::-1], b[:, ::-1]))


def test_many_segments_at_once_answer_as_one_at_a_time():
    """``segments_blocked`` walks every segment's strips in one pass: the same answers as
    ``segment_blocked`` one by one, on lattice points, grid lines, points, the border, off the map
    and not finite."""
    rng = np.random.default_rng(9)
    answers = set()
    for trial in range(40):
        free = random_grid(rng, (12, 15), 0.2)
        if trial % 2:   # on the half lattice: along grid lines, through corners and pinch points
            a = rng.integers(-2, 32, (150, 2)) / 2.0
            b = a + rng.integers(-12, 13, (150, 2)) / 2.0
        else:
            a, b = rng.uniform(-0.5, 15.5, (2, 150, 2))
        a[::13] = b[::13]           # points
        a[3], b[5] = (np.nan, 1.0), (2.0, np.inf)
        got = segments_blocked(free, a, b)
        want = [segment_blocked(free, p, q) for p, q in zip(a, b)]
        assert got.tolist() == want
        answers.update(want)
    assert answers == {True, False}


def test_reference_agrees_with_dense_sampling_away_from_the_eps_band():
    """An independent check: dense sampling plus a distance test to every obstacle square."""
    rng = np.random.default_rng(11)
    free = random_grid(rng, (12, 12), 0.25)
    rows, cols = np.nonzero(~free)
    lo = np.stack([cols, rows], 1).astype(float)
    checked = 0
    for _ in range(400):
        a, b = rng.uniform(0.05, 11.95, (2, 2))
        t = np.linspace(0, 1, 4000)[:, None]
        samples = a + t * (b - a)
        gap = np.maximum(np.maximum(lo[None] - samples[:, None], samples[:, None] - (lo[None] + 1)), 0)
        distance = np.hypot(gap[..., 0], gap[..., 1]).min() if len(lo) else np.inf
        if distance > 0.01:
            assert not segment_blocked(free, a, b)
            checked += 1
        inside = ((samples[:, None] > lo[None] + 0.01) & (samples[:, None] < lo[None] + 0.99)).all(-1).any()
        if inside:
            assert segment_blocked(free, a, b)
            checked += 1
    assert checked > 300


def test_validate_path_and_length():
    free = grid("""
    ...
    .#.
    ...
    """)
    around = np.array([[0.5, 0.5], [2.5, 0.5], [2.5, 2.5]])
    assert validate_path(free, around)
    assert math.isclose(path_length(around), 4.0)
    assert not validate_path(free, np.array([[0.5, 0.5], [2.5, 2.5]]))
    assert validate_path(free, np.array([[0.5, 0.5]]))
    assert not validate_path(free, np.zeros((0, 2)))


def brute_inflate(free: np.ndarray, radius: float) -> np.ndarray:
    """A cell stays free when its square keeps >= r from every obstacle square, the outside's
    included: the distance between unit squares (x, y) and (x', y') is
    hypot(max(|x - x'| - 1, 0), max(|y - y'| - 1, 0))."""
    height, width = free.shape
    pad = int(math.ceil(radius)) + 2
    big = np.pad(free, pad, constant_values=False)
    ys, xs = np.nonzero(~big)
    out = np.zeros_like(free)
    for y in range(height):
        for x in range(width):
            if free[y, x]:
                gap = np.hypot(np.maximum(np.abs(xs - (x + pad)) - 1, 0), np.maximum(np.abs(ys - (y + pad)) - 1, 0))
                out[y, x] = gap.min() >= radius
    return out


@pytest.mark.parametrize("radius", [0.5, 1.0, 1.5, 2.3, 3.0, 4.0, math.sqrt(5)])
def test_inflate_matches_brute_force(radius):
    rng = np.random.default_rng(int(radius * 10))
    for _ in range(3):
        free = random_grid(rng, (17, 23), 0.08)
        np.testing.assert_array_equal(inflate(free, radius), brute_inflate(free, radius))


def dense_clearance(free: np.ndarray, path: np.ndarray) -> float:
    """Clearance by sampling the path every 0.01 px against every obstacle square (and the outside)."""
    height, width = free.shape
    points = np.concatenate([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) * 100)))
                             for a, b in zip(path[:-1], path[1:])])
    rows, cols = np.nonzero(~free)
    dx = np.maximum(np.maximum(cols[None] - points[:, :1], points[:, :1] - cols[None] - 1), 0)
    dy = np.maximum(np.maximum(rows[None] - points[:, 1:], points[:, 1:] - rows[None] - 1), 0)
    border = np.min([points[:, 0], width - points[:, 0], points[:, 1], height - points[:, 1]])
    return float(min(np.hypot(dx, dy).min(), border))


def test_path_clearance_is_exact_against_dense_sampling():
    rng = np.random.default_rng(4)
    for _ in range(20):
        free = random_grid(rng, (20, 24), 0.06)
        path = rng.uniform(0.5, 19.5, size=(3, 2))
        exact = path_clearance(free, path)
        # Sampling finds a point at most 0.005 px from the true nearest one.
        assert exact <= dense_clearance(free, path) + 1e-12
        assert dense_clearance(free, path) - exact <= 0.006


def test_path_clearance_with_a_reach_is_exact_near_and_a_bound_beyond():
    """With a finite reach (the one keeps_clearance asks for), long segments are looked at in pieces,
    the obstacles of every piece's window gathered at once: the answer is the dense sampling's where
    the path comes within reach of an obstacle, and never below the true clearance elsewhere."""
    rng = np.random.default_rng(6)
    near_cases = 0
    for _ in range(25):
        free = random_grid(rng, (48, 64), 0.02)
        path = rng.uniform(0.5, [63.5, 47.5], size=(4, 2))
        reach = float(rng.uniform(1.0, 6.0))
        dense, measured = dense_clearance(free, path), path_clearance(free, path, reach=reach)
        assert measured >= dense - 0.006
        if dense <= reach - 0.006:
            near_cases += 1
            assert measured <= dense + 1e-12 and dense - measured <= 0.006
    assert near_cases >= 10


def test_the_windows_gathered_at_once_are_the_windows_one_by_one():
    rng = np.random.default_rng(9)
    free = random_grid(rng, (30, 41), 0.2)
    low = np.maximum(rng.integers(-3, 35, size=(40, 2)), 0)
    high = np.clip(low + rng.integers(-2, 14, size=(40, 2)), 0, [41, 30])
    one_by_one = [(k, x, y) for k, ((x0, y0), (x1, y1)) in enumerate(zip(low, high))
                  for y in range(y0, y1) for x in range(x0, x1) if not free[y, x]]
    gathered = [tuple(map(int, cell)) for cell in zip(*lines._windows_gathered(free, low, high))]
    assert sorted(gathered) == sorted(one_by_one) and len(one_by_one) > 100


def test_a_path_on_the_grown_grid_keeps_the_radius():
    rng = np.random.default_rng(8)
    for radius in (0.7, 2.0, 3.0):
        free = random_grid(rng, (40, 40), 0.03)
        grown = inflate(free, radius)
        rows, cols = np.nonzero(grown)
        for _ in range(30):
            a, b = rng.integers(0, len(rows), 2)
            path = np.array([[cols[a] + 0.5, rows[a] + 0.5], [cols[b] + 0.5, rows[b] + 0.5]])
            if validate_path(grown, path):
                assert keeps_clearance(free, path, radius), (radius, path)
                assert path_clearance(free, path) >= radius - 1e-9


def test_inflate_zero_is_identity_and_negative_is_refused():
    free = random_grid(np.random.default_rng(0), (9, 9), 0.3)
    np.testing.assert_array_equal(inflate(free, 0), free)
    with pytest.raises(ValueError):
        inflate(free, -1)


def test_clearance_is_distance_to_nearest_obstacle_centre():
    free = random_grid(np.random.default_rng(5), (11, 13), 0.1)
    c = clearance(free)
    big = np.pad(free, 1, constant_values=False)
    ys, xs = np.nonzero(~big)
    for y, x in zip(*np.nonzero(free)):
        assert abs(c[y, x] - np.hypot(xs - (x + 1), ys - (y + 1)).min()) < 1e-4


def test_default_endpoints_are_nearest_free_cells_to_the_corners():
    free = np.ones((10, 12), dtype=bool)
    free[:3, :3] = False
    free[-2:, -4:] = False
    start, goal = resolve_endpoints(free)
    rows, cols = np.nonzero(free)
    d_start = np.hypot(cols + 0.5, rows + 0.5)
    d_goal = np.hypot(cols + 0.5 - 12, rows + 0.5 - 10)
    assert math.isclose(np.hypot(start[0] + 0.5, start[1] + 0.5), d_start.min())
    assert math.isclose(np.hypot(goal[0] + 0.5 - 12, goal[1] + 0.5 - 10), d_goal.min())
    assert free[start[1], start[0]] and free[goal[1], goal[0]]


@pytest.mark.parametrize("cell, message", [((12, 0), "off the map"), ((-1, 3), "off the map"),
                                           ((0, 0), "inside an obstacle")])
def test_explicit_endpoints_are_checked(cell, message):
    free = np.ones((10, 12), dtype=bool)
    free[0, 0] = False
    with pytest.raises(EndpointError, match=message):
        resolve_endpoints(free, start=cell)
    with pytest.raises(EndpointError, match=message):
        resolve_endpoints(free, goal=cell)


def test_endpoint_inside_the_robot_radius_says_so():
    free = np.ones((10, 10), dtype=bool)
    free[5, 5] = False
    with pytest.raises(EndpointError, match="within the robot radius"):
        resolve_endpoints(inflate(free, 2), start=(5, 4), base_free=free)


def test_nearest_free_cell_window_search_equals_a_full_scan():
    from mnhs_taichi.maps.grid import nearest_free_cell

    rng = np.random.default_rng(12)
    for _ in range(300):
        height, width = (int(v) for v in rng.integers(1, 60, 2))
        free = rng.random((height, width)) < rng.uniform(0.01, 0.5)
        if not free.any():
            continue
        corner = (rng.uniform(-5, width + 5), rng.uniform(-5, height + 5))
        rows, cols = np.nonzero(free)
        k = int(np.argmin(np.hypot(cols + 0.5 - corner[0], rows + 0.5 - corner[1])))
        assert nearest_free_cell(free, corner) == (cols[k], rows[k])


def test_connected_equals_a_breadth_first_search():
    from mnhs_taichi.maps.grid import connected

    rng = np.random.default_rng(12)
    for _ in range(150):
        free = random_grid(rng, (13, 17), 0.42)
        a, b = (tuple(int(v) for v in rng.integers(0, (17, 13))) for _ in range(2))
        assert connected(free, a, b) == (b in reachable_cells(free, a)), (a, b)


def test_connected_by_blocks_first_equals_a_breadth_first_search():
    """Grids large enough for the blocks to be asked first (``blocks_connected``): the answer is the
    search's either way, the blocks never claim a way the cells do not have, and they do answer
    some of the questions (else the test would not reach them). Most grids have a wall across, some
    with a one-cell door, so free blocks lie on both sides of a closed wall."""
    from mnhs_taichi.maps.grid import blocks_connected, connected

    rng = np.random.default_rng(5)
    answered = 0
    for k in range(120):
        shape = (int(rng.integers(16, 70)), int(rng.integers(16, 70)))
        free = random_grid(rng, shape, [0.01, 0.03, 0.08, 0.3][k % 4])
        if k % 3:   # a wall across, with a door one cell wide in one of two
            wall = int(rng.integers(4, shape[1] - 4))
            free[:, wall] = False
            free[int(rng.integers(0, shape[0])), wall] = k % 3 == 2
        a, b = (tuple(int(v) for v in rng.integers(0, shape[::-1])) for _ in range(2))
        truth, before = b in reachable_cells(free, a), free.copy()
        by_blocks = bool(free[a[1], a[0]] and free[b[1], b[0]]) and blocks_connected(free, a, b)
        assert connected(free, a, b) == truth, (k, a, b)
        assert truth or not by_blocks, (k, a, b)
        assert np.array_equal(free, before)   # the fill looks at the grid's own bytes, never writes
        answered += by_blocks
    assert answered >= 10


def test_nearest_segments_are_the_densely_sampled_nearest():
    """Each point's nearest segment of a polyline (the first of equals) and its distance, against
    every segment sampled at 2,001 points; a segment of length zero included."""
    rng = np.random.default_rng(12)
    for _ in range(10):
        polyline = rng.uniform(0, 100, size=(int(rng.integers(2, 9)), 2))
        polyline[1] = polyline[0] if rng.random() < 0.3 else polyline[1]
        points = rng.uniform(-20, 120, size=(40, 2))
        index, gap = nearest_segments(polyline, points)
        t = np.linspace(0.0, 1.0, 2001)[:, None]
        for k, point in enumerate(points):
            sampled = [np.hypot(*(a + t * (b - a) - point).T).min() for a, b in zip(polyline[:-1], polyline[1:])]
            assert abs(gap[k] - min(sampled)) <= 0.05 and sampled[index[k]] <= min(sampled) + 0.05
            assert nearest_segment(polyline, point) == (index[k], gap[k])
