"""The grid route of the exact planner (``exact/funnel.py``, ``bounds.grid_route``): the rows of free
cells against a scan of each row, the funnel's path against the corner search and the rectangle
oracle, and the breadth-first search of the lower bound against a plain one in Python."""

import itertools
from collections import deque

import cv2
import numpy as np
import pytest
from conftest import MOVINGAI, corner_search, random_grid

from kernels import corners as kernel
from mnhs_taichi.exact import funnel
from mnhs_taichi.exact.bounds import grid_route
from mnhs_taichi.exact.corners import CornerGraph, shortest_path
from mnhs_taichi.exact.taut import is_taut
from mnhs_taichi.maps.movingai import parse_map
from mnhs_taichi.oracles.rectangles import any_angle_optimum

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def without_holes(free: np.ndarray) -> np.ndarray:
    """``free`` with every obstacle piece that does not reach the border (8-connected) cleared."""
    obstacle = np.pad(~free, 1, constant_values=True).astype(np.uint8)
    _, label = cv2.connectedComponents(obstacle, connectivity=8)
    return ~(label == label[0, 0])[1:-1, 1:-1]


def region_cells(free: np.ndarray) -> np.ndarray:
    """The cell centres (x, y) of the largest 4-connected piece of ``free``: any two are joined."""
    _, label, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return np.argwhere(label == biggest)[:, ::-1] + 0.5


def test_runs_are_the_rows_stretches_of_free_cells():
    rng = np.random.default_rng(0)
    grid = CornerGraph(random_grid(rng, (17, 23), 0.4)).grid
    label, row, first, end = funnel.runs(grid)
    expected = []
    for r in range(grid.shape[0]):
        c = 0
        while c < grid.shape[1]:
            if grid[r, c]:
                start = c
                while c < grid.shape[1] and grid[r, c]:
                    c += 1
                expected.append((r, start, c))
            else:
                c += 1
    assert list(zip(row.tolist(), first.tolist(), end.tolist())) == expected
    for k, (r, a, b) in enumerate(expected):
        assert (label[r, a:b] == k).all()
    assert (label[grid == 0] == -1).all()


def test_overlapping_runs_are_those_sharing_a_column():
    rng = np.random.default_rng(1)
    grid = CornerGraph(random_grid(rng, (19, 27), 0.45)).grid
    _, row, first, end = funnel.runs(grid)
    a, b = funnel.overlaps(row, first, end, grid.shape[1])
    expected = {(i, j) for i in range(len(row)) for j in range(len(row))
                if row[j] == row[i] + 1 and first[j] < end[i] and first[i] < end[j]}
    assert set(zip(a.tolist(), b.tolist())) == expected and len(a) == len(expected)


@pytest.mark.parametrize("seed", range(3))
def test_without_holes_the_runs_form_a_tree(seed):
    """One edge fewer than runs in each free region: every path crosses the same chain of runs."""
    free = without_holes(random_grid(np.random.default_rng(seed), (40, 50), 0.4))
    grid = CornerGraph(free).grid
    _, row, first, end = funnel.runs(grid)
    a, _ = funnel.overlaps(row, first, end, grid.shape[1])
    regions = cv2.connectedComponents(grid, connectivity=4)[0] - 1   # less the obstacle's label
    assert len(a) == len(row) - regions
    with_hole = free.copy()
    with_hole[20:22, 24:27] = False
    with_hole[19:23, 23:28] |= ~np.pad(np.ones((2, 3), bool), 1)   # a ring of free cells round it
    grid = CornerGraph(with_hole).grid
    _, row, first, end = funnel.runs(grid)
    a, _ = funnel.overlaps(row, first, end, grid.shape[1])
    assert len(a) > len(row) - (cv2.connectedComponents(grid, connectivity=4)[0] - 1)


def test_a_loop_through_a_run_is_cut_out_of_the_channel():
    grid = np.zeros((5, 6), dtype=np.uint8)
    grid[1, 1:5] = 1      # run 0
    grid[2, 1:3] = 1      # run 1
    grid[2, 4] = 1        # run 2
    grid[3, 1:5] = 1      # run 3
    label = funnel.runs(grid)[0]
    # Down through run 1, back up into run 0, down through run 2 into run 3: 0 -> 2 -> 3.
    cells = np.array([[1, 1], [1, 2], [2, 1], [3, 1], [4, 2], [4, 3], [3, 3]])
    assert funnel.channel(label, cells).tolist() == [0, 2, 3]


def test_the_funnel_kernel_bends_where_the_python_funnel_does():
    from kernels import funnel as compiled

    rng = np.random.default_rng(4)
    checked = 0
    for trial in range(8):
        free = random_grid(rng, (30, 40), 0.3)
        graph = CornerGraph(free)
        label, row, first, end = graph.runs
        cells = region_cells(free)
        for _ in range(6):
            a, b = cells[rng.choice(len(cells), 2, replace=False)]
            ends = (int(label[int(y) + 1, int(x) + 1]) for x, y in (a, b))
            chain = funnel.tree_chain(graph.run_tree, *ends)
            start, goal = graph.doubled([a, b])
            left, right = funnel.portals(chain, row, first, end)
            expected = funnel.funnel(start, goal, left, right)
            left, right = (np.concatenate([[start], side, [goal]]) for side in (left, right))
            assert np.array_equal(funnel.straightened(compiled.funnel(left, right)), expected)
            checked += len(expected) > 2
    assert checked >= 20   # most with bends


@pytest.mark.parametrize("seed", range(4))
def test_without_holes_the_route_is_the_optimum(seed):
    rng = np.random.default_rng(seed)
    free = without_holes(random_grid(rng, (24, 32), 0.35))
    graph = CornerGraph(free)
    assert graph.simply_connected
    cells = np.concatenate([region_cells(free), np.argwhere(free)[:5, ::-1] + 0.5])   # and a few anywhere
    checked = 0
    for _ in range(12):
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        expected, length = corner_search(graph, source, target)
        route = grid_route(graph, free, source, target)
        if not np.isfinite(length):
            assert route is None
            continue
        vertices, found, expanded = route
        assert is_taut(graph, vertices) and expanded == 0   # the runs' tree: no grid search
        # The optimum is unique where there are no holes: the same vertices, the same sum.
        assert np.array_equal(vertices, expected) and found == length
        assert shortest_path(free, source, target, graph=graph)[1] == length
        checked += 1
    assert checked >= 6


def test_past_the_tree_s_limit_the_grid_path_gives_the_same_chain(monkeypatch):
    from mnhs_taichi.exact import bounds

    free = without_holes(random_grid(np.random.default_rng(8), (30, 40), 0.35))
    graph = CornerGraph(free)
    cells = region_cells(free)
    rng = np.random.default_rng(9)
    pairs = [cells[rng.choice(len(cells), 2, replace=False)] for _ in range(8)]
    from_tree = [grid_route(graph, free, a, b) for a, b in pairs]
    monkeypatch.setattr(bounds, "RUN_TREE_LIMIT", 0)
    for (a, b), tree in zip(pairs, from_tree):
        vertices, length, expanded = grid_route(graph, free, a, b)
        assert np.array_equal(vertices, tree[0]) and length == tree[1] and expanded > 0 == tree[2]


def test_on_a_maze_of_wide_corridors_the_route_is_the_search_s():
    free = parse_map(MOVINGAI / "maze512-4-0.map")[:96, :96]
    graph = CornerGraph(free)
    assert graph.simply_connected
    cells = region_cells(free)
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(10):
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        expected, length = corner_search(graph, source, target)
        if np.isfinite(length):
            vertices, found, _ = grid_route(graph, free, source, target)
            assert np.array_equal(vertices, expected) and found == length
            checked += 1
    assert checked >= 5


@pytest.mark.parametrize("seed", range(3))
def test_with_holes_the_route_bounds_the_optimum_and_the_search_still_finds_it(seed):
    rng = np.random.default_rng(10 + seed)
    free = np.ones((24, 32), dtype=bool)
    for top, left in itertools.product(range(0, 24, 5), range(0, 32, 5)):   # blocks apart: the oracle's
        if rng.random() < 0.7:
            free[top + 1:top + 1 + rng.integers(1, 4), left + 1:left + 1 + rng.integers(1, 4)] = False
    graph = CornerGraph(free)
    assert not graph.simply_connected
    cells = np.argwhere(free)[:, ::-1] + 0.5
    checked = 0
    for _ in range(10):
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        optimum = any_angle_optimum(free, source, target)
        route = grid_route(graph, free, source, target)
        vertices, length, _ = shortest_path(free, source, target, graph=graph)
        if not np.isfinite(optimum):
            assert route is None and not np.isfinite(length)
            continue
        ahead = kernel.sight(graph.grid, graph.clearance, route[0][:-1], route[0][1:])
        assert ahead.all() and route[1] >= optimum * (1 - 1e-12)
        assert length == pytest.approx(optimum, rel=1e-9)
        checked += 1
    assert checked >= 5


def test_the_breadth_first_search_is_a_plain_one_s():
    rng = np.random.default_rng(5)
    grid = CornerGraph(random_grid(rng, (30, 41), 0.3)).grid
    source = tuple(np.argwhere(grid == 1)[7])
    expected = np.full(grid.shape, -1)
    expected[source] = 0
    queue = deque([source])
    while queue:
        r, c = queue.popleft()
        for dr, dc in [(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b]:
            if grid[r + dr, c + dc] and expected[r + dr, c + dc] < 0:
                expected[r + dr, c + dc] = expected[r, c] + 1
                queue.append((r + dr, c + dc))
    assert np.array_equal(kernel.steps_from(grid, source), expected)
    # With a limit: the same counts up to it, none beyond (the search's bound needs no more).
    limited = kernel.steps_from(grid, source, 9)
    near = (expected >= 0) & (expected <= 9)
    assert np.array_equal(limited[near], expected[near]) and (limited[~near] == -1).all()
