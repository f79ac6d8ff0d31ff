"""The exact planner's interval search (``exact/intervals.py``, Polyanya on the runs): its lengths
against the corner search's and the rectangle oracle's, its paths walked by the exact sight rule,
its bound, its slices (interrupt and a pool that grows)."""

import math

import numpy as np
import pytest
from conftest import corner_search, random_grid

from mnhs_taichi.exact import CornerGraph
from mnhs_taichi.exact import intervals
from mnhs_taichi.exact.bounds import polyline_length
from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.search.core import SearchInterrupted


def _maps(rng, count):
    """Random grids of every kind the planner meets: scattered cells, blocks, small and larger."""
    for k in range(count):
        low, high = (30, 70) if k % 4 == 0 else (2, 24)
        shape = tuple(int(v) for v in rng.integers(low, high, 2))
        if k % 3 == 0:   # blocks of 4 x 4 cells, some cells missing
            blocks = rng.random((shape[0] // 4 + 1, shape[1] // 4 + 1)) > 0.35
            cells = np.kron(blocks, np.ones((4, 4), dtype=bool))[:shape[0], :shape[1]]
            yield cells & (rng.random(shape) > 0.05)
        else:
            yield random_grid(rng, shape, float(rng.uniform(0.05, 0.5)))


def _search(graph, source, target, **kwargs):
    return intervals.interval_search(graph, graph.doubled(source), graph.doubled(target), **kwargs)


def test_the_interval_search_equals_the_corner_search(taichi_cpu):
    from kernels import corners as kernel

    rng = np.random.default_rng(7)
    compared = joined = 0
    for free in _maps(rng, 240):
        cells = np.argwhere(free)[:, ::-1] + 0.5
        if len(cells) < 2:
            continue
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        graph = CornerGraph(free)
        _, expected = corner_search(graph, source, target)
        vertices, length, _ = _search(graph, source, target)
        compared += 1
        if math.isinf(expected):
            assert math.isinf(length) and len(vertices) == 0
            continue
        assert length == pytest.approx(expected, rel=1e-9)
        assert length == polyline_length(vertices)
        assert (vertices[0] == graph.doubled(source)).all() and (vertices[-1] == graph.doubled(target)).all()
        assert kernel.sight(graph.grid, graph.clearance, vertices[:-1], vertices[1:]).all()
        joined += 1
    assert compared >= 230 and joined >= 150


def test_the_interval_search_equals_the_rectangle_oracle(taichi_cpu):
    rng = np.random.default_rng(3)
    free = np.ones((40, 56), dtype=bool)
    for top in range(2, 36, 6):          # rectangles apart: the oracle's kind of map
        for left in range(2, 50, 7):
            if rng.random() < 0.75:
                free[top:top + rng.integers(1, 5), left:left + rng.integers(1, 6)] = False
    graph = CornerGraph(free)
    cells = np.argwhere(free)[:, ::-1] + 0.5
    for _ in range(12):
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        expected = any_angle_optimum(free, source, target)
        assert _search(graph, source, target)[1] == pytest.approx(expected, rel=1e-9)


def test_a_path_may_walk_along_an_obstacle_s_side(taichi_cpu):
    # One blocked cell between start and goal in one row: the optimum passes under (or over) it,
    # from one of its corners along its side to the other, a walk on the line between two rows.
    free = np.ones((5, 9), dtype=bool)
    free[2, 4] = False
    free[1, 3:6] = False   # over it: blocked, so the path goes under
    graph = CornerGraph(free)
    vertices, length, _ = _search(graph, (1.5, 2.5), (7.5, 2.5))
    assert length == pytest.approx(2 * math.hypot(2.5, 0.5) + 1.0, rel=1e-12)
    assert [tuple(p) for p in graph.to_px(vertices)] == [(1.5, 2.5), (4.0, 3.0), (5.0, 3.0), (7.5, 2.5)]


def test_only_paths_under_the_bound_are_looked_for(taichi_cpu):
    free = random_grid(np.random.default_rng(4), (30, 40), 0.1)
    free[:3, :3] = free[-3:, -3:] = True
    graph = CornerGraph(free)
    cells = np.argwhere(free)[:, ::-1] + 0.5
    source, target = cells[0], cells[-1]
    _, optimum, _ = _search(graph, source, target)
    assert math.isfinite(optimum)
    vertices, length, _ = _search(graph, source, target, bound=optimum * (1 + 1e-9))
    assert length == optimum and len(vertices) >= 2
    vertices, length, _ = _search(graph, source, target, bound=optimum * (1 - 1e-9))
    assert math.isinf(length) and len(vertices) == 0


def test_the_search_runs_in_slices_polls_between_them_and_grows_its_pool(taichi_cpu, monkeypatch):
    from kernels import intervals as kernel

    free = random_grid(np.random.default_rng(8), (60, 80), 0.2)
    graph = CornerGraph(free)
    cells = np.argwhere(free)[:, ::-1] + 0.5
    source, target = cells[0], cells[-1]
    expected = _search(graph, source, target)
    statuses = []
    run = kernel.search_slice

    def counting(*args):
        statuses.append(run(*args))
        return statuses[-1]

    monkeypatch.setattr(kernel, "search_slice", counting)
    monkeypatch.setattr(intervals, "SLICE", 16)
    monkeypatch.setattr(intervals, "FIRST_CAPACITY", 1)
    vertices, length, expanded = _search(graph, source, target)
    assert kernel.GROW in statuses and kernel.PAUSED in statuses and statuses[-1] == kernel.FOUND
    assert length == expected[1] and expanded == expected[2] and (vertices == expected[0]).all()
    polls = []
    with pytest.raises(SearchInterrupted):
        _search(graph, source, target, should_stop=lambda: polls.append(1) or len(polls) > 2)
    assert len(polls) == 3   # before the first slice, then between slices until it said stop


def test_unreachable_and_same_run_answers(taichi_cpu):
    free = np.ones((6, 9), dtype=bool)
    free[:, 4] = False
    graph = CornerGraph(free)
    assert math.isinf(_search(graph, (0.5, 0.5), (8.5, 5.5))[1])
    vertices, length, expanded = _search(graph, (0.5, 2.5), (3.5, 2.5))   # one run: in sight
    assert length == 3.0 and len(vertices) == 2 and expanded == 0
