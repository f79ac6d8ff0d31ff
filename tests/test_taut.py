"""The exact optimum without a search where the free space has no holes (``exact/taut.py``),
against the corner search (``corners.shortest_path``) on the same grids: the same vertices and the
same length to the last bit, or no answer."""

import numpy as np
import pytest
from conftest import MOVINGAI, corner_search

from mnhs_taichi.exact import polish
from mnhs_taichi.exact.corners import CornerGraph, clear_of_corners
from mnhs_taichi.exact.taut import taut_optimum
from mnhs_taichi.maps.grid import without_holes
from mnhs_taichi.geometry import path_length
from mnhs_taichi.maps.movingai import parse_map
from mnhs_taichi.problem import Problem

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def padded(free: np.ndarray) -> np.ndarray:
    return CornerGraph(free).grid   # the map padded with obstacle, 1 = free


def test_holes_are_obstacles_the_free_space_goes_round():
    room = np.ones((12, 12), dtype=bool)
    assert without_holes(padded(room))
    post = room.copy()
    post[5:7, 5:7] = False
    assert not without_holes(padded(post))                 # a post: paths go either side
    wall = room.copy()
    wall[0:8, 5] = False
    assert without_holes(padded(wall))                     # a wall from the border: one way round
    pinch = room.copy()
    pinch[0:4, 5] = False
    pinch[4:8, 6] = False                                     # meets the wall at a corner only:
    assert without_holes(padded(pinch))                    # no way between (the corner rule)
    gap = room.copy()
    gap[0:4, 5] = False
    gap[5:8, 5] = False                                       # a free cell between: a way through
    assert not without_holes(padded(gap))
    for free in (room, post, wall, pinch, gap):                # the map itself: the same answer
        assert without_holes(free) == without_holes(padded(free))


def maze_window() -> np.ndarray:
    """64 x 64 of maze512-1-0: a perfect maze's walls reach its border, so no holes."""
    free = parse_map(MOVINGAI / "maze512-1-0.map")[100:164, 200:264]
    assert without_holes(padded(free))
    return free


def test_the_pulled_optimum_is_the_search_s_on_a_maze():
    free = maze_window()
    graph = CornerGraph(free)
    cells = np.argwhere(free)[:, ::-1] + 0.5
    rng = np.random.default_rng(7)
    answered = searched = 0
    for _ in range(40):
        source, target = cells[rng.choice(len(cells), 2, replace=False)]
        vertices, length = corner_search(graph, source, target)
        if not np.isfinite(length):
            continue   # the window cut the maze apart
        searched += 1
        # The optimum with its bends moved 0.2 px off their corners (as refinement leaves them) and
        # points put in the middle of its segments: pulled taut, it is the optimum again.
        nearly = clear_of_corners(graph, vertices, offset=0.2)
        middles = (nearly[:-1] + nearly[1:]) / 2
        path = np.insert(nearly, np.arange(1, len(nearly)), middles, axis=0)
        found = taut_optimum(graph, path)
        if found is not None:
            answered += 1
            assert np.array_equal(found[0], vertices) and found[1] == length
        found = taut_optimum(graph, nearly)
        assert found is not None and np.array_equal(found[0], vertices) and found[1] == length
    # Exercised, though a point in the middle of a segment may round into a wall:
    assert searched >= 10 and answered >= searched // 2


def test_no_answer_where_there_are_holes_or_the_path_is_not_taut():
    room = np.ones((30, 40), dtype=bool)
    room[10:20, 15:25] = False
    graph = CornerGraph(room)
    around = np.array([[2.5, 15.5], [14.8, 9.8], [25.2, 9.8], [37.5, 15.5]])   # 0.2 px off the corners
    assert taut_optimum(graph, around) is None                # a hole: another way may be shorter
    room[10:30, 15:25] = False                                # now a wall from the border
    graph = CornerGraph(room)
    assert taut_optimum(graph, around) is not None
    wide = np.array([[2.5, 15.5], [10.5, 5.5], [30.5, 5.5], [37.5, 15.5]])   # bends at no corner
    assert taut_optimum(graph, wide) is None


def test_the_band_polish_gives_what_the_search_gives(monkeypatch):
    """``band_polish`` on refined-like paths in the maze: the pulled optimum where it answers, the
    corner search (forced) otherwise, the same path."""
    free = maze_window()
    cells = np.argwhere(free)[:, ::-1]
    rng = np.random.default_rng(3)
    for _ in range(6):
        start, goal = (tuple(int(v) for v in c) for c in cells[rng.choice(len(cells), 2, replace=False)])
        problem = Problem.build(free, 0.0, start, goal)
        graph = CornerGraph(free)
        vertices, length = corner_search(graph, problem.source, problem.target)
        if not np.isfinite(length):
            continue
        nearly = clear_of_corners(graph, vertices, offset=0.2)
        if len(nearly) < 3 or not problem.accepts(nearly):
            continue
        pulled = polish.band_polish(problem, nearly, problem.accepts, 16.0)
        with monkeypatch.context() as patch:
            patch.setattr(polish, "taut_optimum", lambda graph, path: None)
            searched = polish.band_polish(problem, nearly, problem.accepts, 16.0)
        assert np.array_equal(pulled, searched) and path_length(pulled) < path_length(nearly)
