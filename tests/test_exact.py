"""The exact planner (issue 12): its integer line of sight against a rational reference, its lengths
against the independent exact optima of the Moving AI problems and against the rectangle oracle,
and the corner rule."""

import itertools
import json
import math

import numpy as np
import pytest
from cli import block_image, run_app
from conftest import MOVINGAI, random_grid
from rrd import blueprint_views, read_recording
from references import reference_free

from mnhs_taichi import PlannerConfig, PlanStatus, plan
from mnhs_taichi.exact import CornerGraph
from mnhs_taichi.geometry import keeps_clearance, path_length, validate_path
from mnhs_taichi.maps.movingai import parse_map
from mnhs_taichi.oracles.rectangles import any_angle_optimum

EXACT = PlannerConfig(planner="exact")


def test_integer_sight_equals_the_rational_reference(taichi_cpu):
    from kernels import corners

    rng = np.random.default_rng(12)
    checked = blocked = 0
    for trial in range(6):
        free = random_grid(rng, (7, 8), 0.3)
        graph = CornerGraph(free)
        rows, cols = np.nonzero(free)
        centres = np.stack([cols + 0.5, rows + 0.5], axis=1)
        lattice = graph.to_px(graph.corners)
        # Grid-line points that are not corners too: along walls, through pinch points.
        # (A path never starts at a pinch point: those are left out.)
        extra = np.stack([rng.integers(0, 9, 30), rng.integers(0, 8, 30)], axis=1)
        around = np.pad(np.pad(~free, 1, constant_values=True), 1, constant_values=True)
        i, j = extra[:, 0] + 1, extra[:, 1] + 1
        pinch = (around[j, i] & around[j + 1, i + 1]) | (around[j, i + 1] & around[j + 1, i])
        extra = extra[~pinch].astype(float)
        points = np.concatenate([centres, lattice, extra])
        pick = rng.integers(0, len(points), (120, 2))
        a, b = points[pick[:, 0]], points[pick[:, 1]]
        got = corners.sight(graph.grid, graph.clearance, graph.doubled(a), graph.doubled(b))
        for k in range(len(a)):
            assert got[k] == reference_free(free, a[k], b[k]), (free.astype(int), a[k], b[k])
        checked += len(a)
        blocked += int((~got).sum())
    assert checked == 720 and 100 < blocked < 620   # both answers well represented


def test_what_the_shadows_hide_is_blocked(taichi_cpu):
    """The expansion skips what the squares near a node hide (``kernels/shadows.py``): every hidden
    point must be out of sight by the rational reference, and the shadows must hide most of what is."""
    from kernels import shadows

    rng = np.random.default_rng(21)
    hid = out_of_sight = 0
    for trial in range(3):
        free = random_grid(rng, (30, 30), 0.25)
        graph = CornerGraph(free)
        corners_px = graph.to_px(graph.corners)
        for node in rng.choice(len(graph.corners), 3, replace=False):
            others = rng.choice(np.delete(np.arange(len(graph.corners)), node), 40, replace=False)
            got = shadows.hidden(graph.grid, graph.corners[node], graph.corners[others])
            seen = np.array([reference_free(free, corners_px[node], corners_px[c]) for c in others])
            assert not np.any(got & seen), corners_px[others][got & seen][:5]
            hid += int(got.sum())
            out_of_sight += int((~seen).sum())
    assert hid > 0.6 * out_of_sight   # not a test that passes by hiding nothing


ROWS = json.loads((MOVINGAI / "exact_optima.json").read_text())


@pytest.fixture(scope="module")
def movingai_maps():
    return {name: parse_map(MOVINGAI / name) for name in {row["map"] for row in ROWS}}


def _check_row(movingai_maps, row):
    result = plan(movingai_maps[row["map"]], tuple(row["start"]), tuple(row["goal"]), EXACT)
    assert result.status is PlanStatus.FOUND and result.feasible
    assert validate_path(movingai_maps[row["map"]], result.path)
    assert result.length == pytest.approx(row["exact"], rel=1e-6, abs=2e-6)
    return result


@pytest.mark.parametrize("search", ["intervals", "corners"])
@pytest.mark.parametrize("row", [r for r in ROWS if r["map"] in ("den312d.map", "Berlin_0_256.map",
                                                                 "32room_000.map")],
                         ids=lambda r: f'{r["map"]}:{r["scen_index"]}')
def test_exact_optima_small_maps(taichi_cpu, movingai_maps, row, search, monkeypatch):
    from mnhs_taichi.exact import corners

    if search == "corners":   # the search off the CPU backend (and between lattice points)
        monkeypatch.setattr(corners, "on_cpu", lambda: False)
    _check_row(movingai_maps, row)


@pytest.mark.slow
@pytest.mark.parametrize("row", [r for r in ROWS if r["map"] not in ("den312d.map", "Berlin_0_256.map",
                                                                     "32room_000.map")],
                         ids=lambda r: f'{r["map"]}:{r["scen_index"]}')
def test_exact_optima_512_maps(taichi_cpu, movingai_maps, row):
    result = _check_row(movingai_maps, row)
    # The path bends at about as many corners as the reference's (collinear touches are split).
    assert len(result.path) >= row["vertices"]


def test_equals_the_rectangle_oracle(taichi_cpu):
    from mnhs_taichi.oracles.rectangles import NotRectangles

    rng = np.random.default_rng(5)
    compared = 0
    for _ in range(40):
        free = np.ones((60, 80), dtype=bool)
        for _ in range(7):
            x, y = rng.integers(2, 70), rng.integers(2, 50)
            w, h = rng.integers(2, 12), rng.integers(2, 12)
            free[y:y + h, x:x + w] = False
        try:
            result = plan(free, (0, 0), (79, 59), EXACT)
            expected = any_angle_optimum(free, result.path[0], result.path[-1])
        except NotRectangles:   # two rectangles overlap or touch: not this oracle's kind of map
            continue
        assert result.length == pytest.approx(expected, rel=1e-8)
        compared += 1
        if compared == 8:
            break
    assert compared == 8   # the oracle was really consulted, on 8 maps


def test_a_diagonal_pinch_is_closed(taichi_cpu):
    # A wall of cells touching only at their corners, from the map's top-left corner to cell (7, 7):
    # the straight line between the other two corners passes its pinch points, the path must go
    # around the wall's end at lattice point (8, 8).
    free = np.ones((10, 10), dtype=bool)
    for i in range(8):
        free[i, i] = False
    result = plan(free, (0, 9), (9, 0), EXACT)
    assert result.feasible
    assert result.length == pytest.approx(2 * math.hypot(7.5, 1.5), abs=1e-6)
    assert path_length(result.path) == result.length


def test_robot_radius_is_kept_exactly(taichi_cpu):
    free = block_image() >= 128
    bare = plan(free, (20, 20), (220, 180), EXACT)
    wide = plan(free, (20, 20), (220, 180), PlannerConfig(planner="exact", radius=6.0))
    assert wide.feasible and keeps_clearance(free, wide.path, 6.0)
    assert wide.length > bare.length


def test_a_goal_on_the_start_is_a_path_of_one_point():
    free = np.ones((20, 20), dtype=bool)
    result = plan(free, (3, 3), (3, 3), EXACT)
    assert result.status is PlanStatus.FOUND and result.length == 0.0
    assert np.array_equal(result.path, [[3.5, 3.5]])


def test_unreachable_goal_is_answered_without_a_search():
    free = np.ones((30, 30), dtype=bool)
    free[:, 14:16] = False
    result = plan(free, (0, 0), (29, 29), EXACT)
    assert result.status is PlanStatus.NO_PATH and "not connected" in result.notes[0]


def test_the_app_runs_the_exact_planner(tmp_path):
    image = tmp_path / "block.png"
    import cv2

    cv2.imwrite(str(image), block_image())
    out = tmp_path / "exact.rrd"
    run = run_app("--map", image, "--planner", "exact", "--out", out)
    assert run.returncode == 0, run.stderr
    assert "found" in run.stdout and "intervals expanded" in run.stdout
    recording = read_recording(out)
    assert recording["/map/final/path"]["static"] and "sim_time" in recording["/map/robot"]["timelines"]
    # A wall from the border, no holes: the grid route is the optimum, and the summary says so.
    walled = np.full((60, 80), 255, dtype=np.uint8)
    walled[:45, 38:42] = 0
    cv2.imwrite(str(image), walled)
    run = run_app("--map", image, "--planner", "exact", "--out", tmp_path / "walled.rrd")
    assert run.returncode == 0, run.stderr
    assert "found" in run.stdout and "no holes in the map: no search" in run.stdout
    assert "/map/population" not in recording   # no generations, so no plots in the view either
    assert {kind for kind, _ in blueprint_views(out)} == {"2D", "TextDocument"}


def test_an_interrupt_stops_the_search(taichi_cpu):
    free = np.ones((80, 80), dtype=bool)
    free[10:70:4, 5:75] = False   # a stack of walls: enough corners for more than one poll
    polls = []

    def stop():
        polls.append(1)
        return True

    from mnhs_taichi.planners import make_planner

    result = make_planner(free, (0, 0), (79, 79), EXACT).run(should_stop=stop)
    assert result.status is PlanStatus.INTERRUPTED and not result.feasible and polls


def test_a_batch_with_more_edges_than_room_is_split(taichi_cpu, monkeypatch):
    from kernels import corners
    from mnhs_taichi.exact import corners as exact

    free = np.ones((60, 80), dtype=bool)
    free[5:55:9, 6:76:9] = False   # 48 single cells, 192 corners that mostly see each other
    expected = plan(free, (0, 0), (79, 59), EXACT).length
    overflows = []
    expand = corners.expand

    def counting(*args):
        found = expand(*args)
        overflows.append(found is None)
        return found

    monkeypatch.setattr(exact, "on_cpu", lambda: False)   # the corner search, not the interval search
    monkeypatch.setattr(exact, "HIT_CAPACITY", 1)   # room for one node's edges only
    monkeypatch.setattr(exact, "grid_route", lambda *args: None)   # no bound: a wide search
    monkeypatch.setattr(corners, "expand", counting)
    result = plan(free, (0, 0), (79, 59), EXACT)
    assert any(overflows)
    assert result.length == expected == pytest.approx(any_angle_optimum(free, result.path[0], result.path[-1]))


def test_the_grid_bounds_hold_the_optimum_between_them(taichi_cpu):
    from kernels import corners
    from mnhs_taichi.exact.bounds import grid_bound, grid_route
    from mnhs_taichi.exact.corners import CornerGraph

    rng = np.random.default_rng(3)
    checked = 0
    for trial in range(6):
        free = np.ones((30, 40), dtype=bool)
        if trial % 2 == 0:   # a serpentine: the grid bound far above the straight line
            free[3::6, :-2] = False
            free[6::6, 2:] = False
        else:                # scattered blocks of 1 to 3 cells a side, apart: rectangles for the oracle
            for top, left in itertools.product(range(0, 30, 5), range(0, 40, 5)):
                if rng.random() < 0.7:
                    free[top + 1:top + 1 + rng.integers(1, 4), left + 1:left + 1 + rng.integers(1, 4)] = False
        cells = np.argwhere(free)
        goal = tuple(cells[-1][::-1])
        graph = CornerGraph(free)
        target = graph.doubled([np.add(goal, 0.5)])[0]
        for row, col in cells[rng.choice(len(cells), 8, replace=False)]:
            centre = (col + 0.5, row + 0.5)
            optimum = any_angle_optimum(free, centre, np.add(goal, 0.5))
            lower = grid_bound(corners, graph.grid, graph.doubled([centre]), target)[0]
            route = grid_route(graph, free, centre, np.add(goal, 0.5))
            if math.isinf(optimum):
                assert math.isinf(lower) and route is None
                continue
            upper = route[1]
            assert lower <= optimum + 1e-9 <= upper + 2e-9
            # Counted only as far as the optimum: the same bound here, inf only past it.
            point = graph.doubled([centre])
            assert grid_bound(corners, graph.grid, point, target, optimum)[0] == lower
            short = grid_bound(corners, graph.grid, point, target, lower / 2 - 2)[0]
            assert math.isinf(short) or lower <= 0.0
            checked += 1
    assert checked > 30
