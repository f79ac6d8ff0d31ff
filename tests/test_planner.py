"""The fused planner: quality against the exact optimum, hard maps, reproducibility, the observer."""

import math

import cv2
import numpy as np
import pytest
from conftest import exact_optimum
from references import octile_dijkstra
from maps_fixture import paper_map

from mnhs_taichi import GridMap, PlannerConfig, PlanStatus, load_map, plan
from mnhs_taichi.engine.fitness import Scorer
from mnhs_taichi.geometry import path_clearance, path_length, validate_path
from mnhs_taichi.maps.grid import EndpointError, cell_centre, inflate
from mnhs_taichi.oracles.rectangles import any_angle_optimum

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def assert_valid(free, result, start=None, goal=None):
    assert result.feasible and result.status is PlanStatus.FOUND
    assert validate_path(free, result.path)
    assert result.length == pytest.approx(path_length(result.path))
    if start is not None:
        np.testing.assert_array_equal(result.path[0], cell_centre(start))
        np.testing.assert_array_equal(result.path[-1], cell_centre(goal))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["no_obstacle", "one_obstacle", "complex_1", "complex_2", "far_gap", "switchback"])
def test_paper_scenarios_within_a_tenth_of_a_percent_of_the_exact_optimum(name):
    m = GridMap(free=paper_map(name), name=name)
    result = plan(m, seed=0)
    assert_valid(m.free, result, result.start, result.goal)
    optimum = any_angle_optimum(m.free, result.path[0], result.path[-1])
    assert optimum <= result.length <= optimum * 1.001


def test_paper_pure_ea_without_seeding_or_refinement_still_solves_the_simple_scenarios():
    m = GridMap(free=paper_map("one_obstacle"), name="one")
    result = plan(m, seed=3, config=PlannerConfig(seed_fraction=0.0, refine=False))
    assert_valid(m.free, result)
    assert result.beta == 5 and result.length <= 1.01 * any_angle_optimum(m.free, result.path[0], result.path[-1])
    assert result.history[-1].feasible_share > 0.5


@pytest.mark.slow
def test_the_maze_is_solved_by_default_leg_by_leg_within_a_tenth_of_a_percent_of_the_exact_optimum():
    m = GridMap(free=paper_map("maze"), name="maze")
    result = plan(m, seed=0)
    assert_valid(m.free, result)
    exact = plan(m, config=PlannerConfig(planner="exact")).length
    assert exact * (1 - 1e-9) <= result.length <= exact * 1.001
    assert result.legs == 24 and any("evolved in legs of 8 waypoints" in note for note in result.notes)


@pytest.mark.slow
@pytest.mark.parametrize("name, scen_index", [("den312d.map", 319), ("Berlin_0_256.map", 929),
                                              ("random512-10-0.map", 334), ("8room_000.map", 388)])
def test_moving_ai_paths_are_within_1e_4_of_the_exact_optimum_and_never_shorter(movingai, name, scen_index):
    row = exact_optimum(name, scen_index)
    m = load_map(movingai / name)
    result = plan(m, start=tuple(row["start"]), goal=tuple(row["goal"]), seed=0)
    assert_valid(m.free, result, tuple(row["start"]), tuple(row["goal"]))
    # Shorter than the exact optimum would be a cut corner; these rows' seed is in the optimal class.
    assert row["exact"] * (1 - 1e-6) <= result.length <= row["exact"] * (1 + 1e-4)
    assert result.length < row["octile"]


def test_same_seed_same_path_and_history():
    m = GridMap(free=paper_map("complex_2"), name="c2")
    config = PlannerConfig(generations=15)
    first, second = plan(m, seed=42, config=config), plan(m, seed=42, config=config)
    np.testing.assert_array_equal(first.path, second.path)
    assert [h.best for h in first.history] == [h.best for h in second.history]


def test_explicit_endpoints_and_their_errors():
    free = paper_map("one_obstacle")
    m = GridMap(free=free)
    result = plan(m, start=(100, 900), goal=(900, 100), config=PlannerConfig(generations=20))
    assert_valid(free, result, (100, 900), (900, 100))
    with pytest.raises(EndpointError, match="inside an obstacle"):
        plan(m, start=(300, 400))
    with pytest.raises(EndpointError, match="off the map"):
        plan(m, goal=(1000, 5))


def test_robot_radius_keeps_the_path_clear_of_obstacles():
    free = paper_map("one_obstacle")
    radius = 12.0
    result = plan(GridMap(free=free), config=PlannerConfig(radius=radius, generations=40))
    assert_valid(inflate(free, radius), result)
    # Distance from the path to the one obstacle, the rectangle [250, 700] x [380, 620] (maps/generate.py).
    samples = np.concatenate([np.linspace(a, b, 200) for a, b in zip(result.path[:-1], result.path[1:])])
    gap_x = np.maximum(np.maximum(250 - samples[:, 0], samples[:, 0] - 700), 0)
    gap_y = np.maximum(np.maximum(380 - samples[:, 1], samples[:, 1] - 620), 0)
    assert np.hypot(gap_x, gap_y).min() >= radius - 1e-6
    assert path_clearance(free, result.path) >= radius - 1e-9


def test_a_radius_of_3_is_kept_exactly_on_every_paper_map():
    # Before the exact inflation a 3 px robot came 2.831 px from an obstacle on complex_2.
    for name in ("complex_1", "complex_2", "far_gap"):
        free = paper_map(name)
        result = plan(free, config=PlannerConfig(radius=3.0, generations=15))
        assert result.feasible and path_clearance(free, result.path) >= 3.0 - 1e-9, name


def test_monotone_keeps_only_forward_edges():
    m = GridMap(free=paper_map("complex_1"))
    result = plan(m, config=PlannerConfig(monotone=True, generations=30, refine=False))
    assert_valid(m.free, result)
    direction = result.path[-1] - result.path[0]
    progress = (result.path - result.path[0]) @ direction
    assert (np.diff(progress) >= -1e-6).all()


def test_observer_gets_a_snapshot_per_generation_and_can_stop_the_run():
    seen = []

    class Recorder:
        def on_start(self, problem):
            seen.append(("start", problem.beta))

        def on_generation(self, snap):
            seen.append(snap)

        def on_finish(self, result):
            seen.append(("finish", result.status))

    m = GridMap(free=paper_map("complex_1"))
    config = PlannerConfig(population=30, generations=12)
    plan(m, config=config, recorder=Recorder())
    snaps = [s for s in seen if not isinstance(s, tuple)]
    assert seen[0] == ("start", 5) and seen[-1] == ("finish", PlanStatus.FOUND)
    assert [s.generation for s in snaps] == list(range(12))
    last = snaps[-1]
    assert last.waypoints.shape == (30, 5, 2) and last.best_waypoints.shape == (5, 2)
    assert last.best_edges.shape[1:] == (2, 2) and len(last.best_path) >= 2
    assert validate_path(m.free, last.best_path)
    generations = []

    class Counter:
        def on_generation(self, snap):
            generations.append(snap.generation)

    stopped = plan(m, config=config, observer=Counter(), should_stop=lambda: len(generations) >= 3)
    assert stopped.status is PlanStatus.INTERRUPTED and len(stopped.history) == 3 and stopped.feasible


def test_infeasibility_gap_leads_toward_a_connection():
    inf = np.inf
    # Vertices 0 (source) .. 3 (goal): 0-1 connected, 2-3 connected, nothing between.
    adj = np.full((4, 4), inf)
    for i, j in ((0, 1), (2, 3)):
        adj[i, j] = adj[j, i] = 1.0
    np.fill_diagonal(adj, 0)
    points = np.array([[0, 0], [10, 0], [13, 4], [30, 0]], np.float32)
    length, path, gap = Scorer(alpha=2, stop="optimal")(adj, points)
    assert math.isinf(length) and gap == pytest.approx(5.0)  # from vertex 1 to vertex 2
    adj[1, 2] = adj[2, 1] = 5.0
    length, path, gap = Scorer(alpha=2, stop="optimal")(adj, points)
    assert length == pytest.approx(7.0) and gap == 0 and path.tolist() == [0, 1, 2, 3]


def test_grid_planner_returns_the_octile_path():
    m = GridMap(free=paper_map("far_gap")[::4, ::4].copy())
    for alpha in (1, 2):
        result = plan(m, config=PlannerConfig(planner="mnhs", alpha=alpha))
        assert_valid(m.free, result)
        # The independent Dijkstra's 8-connected optimum (no corner cutting), in cells = px here.
        assert result.length == pytest.approx(octile_dijkstra(m.free, result.start, result.goal), rel=1e-12)
        assert result.expanded > 0 and np.all(np.abs(np.diff(result.path, axis=0)) <= 1.0)


@pytest.mark.slow
def test_committed_maps_match_their_generator_and_figure1_is_solved():
    from conftest import PROJECT
    from maps_fixture import generate

    for name, image in generate.all_maps().items():
        np.testing.assert_array_equal(load_map(PROJECT / "maps" / f"{name}.png").free, image >= 128, err_msg=name)
    assert (PROJECT / "maps" / "lab.yaml").read_text() == generate.LAB_YAML
    np.testing.assert_array_equal(cv2.imread(str(PROJECT / "maps" / "lab.pgm"), cv2.IMREAD_UNCHANGED),
                                  generate.lab_map())
    m = load_map(PROJECT / "maps" / "figure1_maze.png")
    result = plan(m, seed=0)
    assert_valid(m.free, result, result.start, result.goal)
    # An any-angle path is never longer than the 8-connected grid optimum between the same cells.
    from mnhs_taichi.search.mnhs import mnhs_grid

    assert result.length <= mnhs_grid(m.free, result.start, result.goal, alpha=1).cost
