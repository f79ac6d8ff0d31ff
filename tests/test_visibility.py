"""The map prepared for exact queries (``mnhs_taichi.exact.prepare``): its edges against a brute
force over every pair of corners with the rational sight rule, its answers against the lazy exact
planner, the rectangle oracle and the Moving AI optima, and what ``prepare`` promises."""

import json

import numpy as np
import pytest
from conftest import MOVINGAI, random_grid
from references import reference_free

from mnhs_taichi import PlannerConfig, PlanStatus, plan
from mnhs_taichi.exact import CornerGraph, VisibilityGraph, prepare
from mnhs_taichi.exact.corners import corner_graph
from mnhs_taichi.geometry import keeps_clearance, validate_path
from mnhs_taichi.maps import GridMap
from mnhs_taichi.maps.grid import inflate
from mnhs_taichi.maps.movingai import parse_map
from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.search.core import SearchInterrupted

EXACT = PlannerConfig(planner="exact")
ROWS = json.loads((MOVINGAI / "exact_optima.json").read_text())


def tangent(corner, quadrant, other) -> bool:
    """Does the line from ``corner`` to ``other`` (px) keep the corner's obstacle square on one side?
    The square's three other corners all on one closed side of the line, by exact integer crosses."""
    d = np.subtract(other, corner)
    sides = [d[0] * qy - d[1] * qx for qx, qy in ((quadrant[0], 0), (0, quadrant[1]), tuple(quadrant))]
    return not (max(sides) > 0 and min(sides) < 0)


def edge_set(visibility: VisibilityGraph) -> set:
    graph = visibility.graph
    px = {tuple(p): i for i, p in enumerate(graph.to_px(graph.corners).tolist())}
    names = [px[tuple(p)] for p in graph.to_px(visibility.nodes[:, :2]).tolist()]
    tails = np.repeat(np.arange(len(visibility.nodes)), np.diff(visibility.offsets))
    return {(names[a], names[b]) for a, b in zip(tails.tolist(), visibility.targets.tolist())}


def test_the_edges_are_the_pairs_in_sight_and_tangent_at_both_ends(taichi_cpu):
    rng = np.random.default_rng(8)
    total = 0
    for trial in range(4):
        free = random_grid(rng, (9, 11), 0.22)
        graph = CornerGraph(free)
        corners = graph.to_px(graph.corners)
        quadrant = graph.quadrant
        expected = set()
        for i in range(len(corners)):
            for j in range(len(corners)):
                if i != j and tangent(corners[i], quadrant[i], corners[j]) and \
                        tangent(corners[j], quadrant[j], corners[i]) and reference_free(free, corners[i], corners[j]):
                    expected.add((i, j))
        got = edge_set(VisibilityGraph(graph))
        assert got == expected
        total += len(expected)
    assert total > 100   # enough edges to mean something


def test_a_launch_with_more_pairs_than_room_is_run_again(taichi_cpu, monkeypatch):
    from kernels import visibility as kernel

    free = random_grid(np.random.default_rng(2), (20, 20), 0.15)
    expected = edge_set(VisibilityGraph(CornerGraph(free)))
    monkeypatch.setattr(kernel, "CAPACITY", 1)
    monkeypatch.setattr(kernel, "CHUNK", 7)   # and the sources in many launches
    assert edge_set(VisibilityGraph(CornerGraph(free))) == expected


@pytest.mark.parametrize("density", [0.1, 0.25, 0.35])
def test_prepared_queries_equal_the_lazy_planner(taichi_cpu, density):
    from mnhs_taichi.maps import memo

    rng = np.random.default_rng(int(density * 100))
    compared = 0
    for _ in range(4):
        free = random_grid(rng, (24, 30), density)
        cells = np.argwhere(free)
        pairs = [tuple(map(tuple, cells[rng.choice(len(cells), 2, replace=False)][:, ::-1])) for _ in range(6)]
        lazy = [plan(free, s, g, EXACT) for s, g in pairs]
        prepare(free)
        for (s, g), expected in zip(pairs, lazy):
            got = plan(free, s, g, EXACT)
            assert got.status is expected.status
            if expected.feasible:
                # The same optimum; a tie may touch other corners, each cleared by CORNER_OFFSET.
                assert got.length == pytest.approx(expected.length, rel=1e-9, abs=1e-6)
                assert validate_path(free, got.path)
                compared += 1
        memo.forget()
    assert compared > 12   # most pairs joined (the rest: both answers no path)


def test_prepared_queries_equal_the_rectangle_oracle(taichi_cpu):
    from mnhs_taichi.oracles.rectangles import NotRectangles

    rng = np.random.default_rng(15)
    compared = 0
    while compared < 6:
        free = np.ones((50, 70), dtype=bool)
        for _ in range(8):
            x, y = rng.integers(2, 60), rng.integers(2, 40)
            free[y:y + rng.integers(2, 10), x:x + rng.integers(2, 10)] = False
        prepare(free)
        result = plan(free, (0, 0), (69, 49), EXACT)
        try:
            expected = any_angle_optimum(free, result.path[0], result.path[-1])
        except NotRectangles:
            continue
        assert result.length == pytest.approx(expected, rel=1e-9)
        compared += 1


@pytest.fixture(scope="module")
def movingai_maps():
    return {name: parse_map(MOVINGAI / name) for name in {row["map"] for row in ROWS}}


def _rows_of(movingai_maps, name):
    prepare(movingai_maps[name])
    for row in (r for r in ROWS if r["map"] == name):
        result = plan(movingai_maps[name], tuple(row["start"]), tuple(row["goal"]), EXACT)
        assert result.status is PlanStatus.FOUND
        assert result.length == pytest.approx(row["exact"], rel=1e-6, abs=2e-6)


@pytest.mark.parametrize("name", ["den312d.map", "Berlin_0_256.map", "32room_000.map"])
def test_prepared_small_maps_give_the_exact_optima(taichi_cpu, movingai_maps, name):
    _rows_of(movingai_maps, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted({r["map"] for r in ROWS} - {"den312d.map", "Berlin_0_256.map", "32room_000.map"}))
def test_prepared_512_maps_give_the_exact_optima(taichi_cpu, movingai_maps, name):
    _rows_of(movingai_maps, name)


def test_prepare_keeps_the_graph_for_the_map_and_radius(taichi_cpu):
    free = np.ones((40, 40), dtype=bool)
    free[10:30, 18:22] = False
    m = GridMap(free=free, name="wall")
    calls = []
    visibility = prepare(m, radius=2.0, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1] == len(visibility.nodes)
    assert prepare(m, radius=2.0) is visibility                      # found, not built again
    assert corner_graph(inflate(free, 2.0)).visibility is visibility  # the planner's grid
    result = plan(m, (5, 20), (35, 20), PlannerConfig(planner="exact", radius=2.0))
    assert result.feasible and keeps_clearance(free, result.path, 2.0)
    lazy_free = free.copy()
    lazy_free[0, 0] = False   # another grid, never prepared, around the same wall
    lazy = plan(lazy_free, (5, 20), (35, 20), PlannerConfig(planner="exact", radius=2.0))
    assert result.length == pytest.approx(lazy.length, rel=1e-12)


def test_a_prepared_map_knows_what_is_not_connected(taichi_cpu):
    free = np.ones((30, 30), dtype=bool)
    free[:, 14:16] = False   # two halves
    free[5:8, 3:6] = False
    prepare(free)
    apart = plan(free, (0, 0), (29, 29), EXACT)
    assert apart.status is PlanStatus.NO_PATH and "not connected" in apart.notes[0]
    same_side = plan(free, (0, 0), (10, 29), EXACT)
    assert same_side.feasible and validate_path(free, same_side.path)


def test_prepare_can_be_stopped(taichi_cpu, monkeypatch):
    from kernels import visibility as kernel

    monkeypatch.setattr(kernel, "CHUNK", 4)
    free = random_grid(np.random.default_rng(4), (20, 20), 0.2)
    polls = []
    with pytest.raises(SearchInterrupted):
        VisibilityGraph(CornerGraph(free), should_stop=lambda: polls.append(1) or len(polls) > 2)
    assert len(polls) == 3


def test_the_touched_corners_are_put_in_in_order():
    free = np.ones((12, 12), dtype=bool)
    for row, col in ((2, 3), (5, 6), (8, 9)):
        free[row, col] = False   # each cell's lower-left corner (col, col) lies on y = x
    graph = CornerGraph(free)
    vertices = graph.doubled([[0.5, 0.5], [11.0, 11.0], [11.0, 0.0]])
    got = graph.to_px(graph.touched(vertices))
    expected = [[0.5, 0.5], [3.0, 3.0], [6.0, 6.0], [9.0, 9.0], [11.0, 11.0], [11.0, 0.0]]
    assert got.tolist() == expected
