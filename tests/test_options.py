"""The options no other test ran (issue 27's list), each against an expectation of its own: the
image, the map's geometry, the search's rule, the exact check of a trajectory."""

import json

import cv2
import numpy as np
import pytest
from cli import block_image, run_app
from conftest import obstacle_gap
from maps_fixture import paper_map

from mnhs_taichi import GridMap, Planner, PlannerConfig, load_map, plan
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.output.files import write_atomic

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def test_invert_swaps_free_and_obstacle(tmp_path):
    image = block_image()
    cv2.imwrite(str(tmp_path / "dark.png"), 255 - image)   # the block is light, the room dark
    assert np.array_equal(load_map(tmp_path / "dark.png", invert=True).free, image >= 128)
    done = run_app("--map", tmp_path / "dark.png", "--invert", "--generations", 2, "--population", 8,
                   "--out", tmp_path / "a.rrd", "--quiet")
    assert done.returncode == 0 and done.stdout == ""   # --quiet: nothing on stdout


def test_unknown_free_crosses_what_blocked_refuses(tmp_path):
    image = np.full((60, 120), 255, np.uint8)
    image[:, 58:62] = 205   # an unknown band across the room
    cv2.imwrite(str(tmp_path / "band.png"), image)
    blocked = run_app("--map", tmp_path / "band.png", "--out", tmp_path / "a.rrd")
    crossed = run_app("--map", tmp_path / "band.png", "--unknown", "free", "--out", tmp_path / "b.rrd",
                      "--generations", 3, "--population", 10)
    assert blocked.returncode == 1 and "start and goal are not connected" in blocked.stdout
    assert crossed.returncode == 0 and "result     found" in crossed.stdout


def test_stop_first_and_monotone_reach_the_search():
    free = block_image() >= 128
    start, goal = (10, 100), (230, 100)
    optimum = any_angle_optimum(free, np.array([10.5, 100.5]), np.array([230.5, 100.5]))
    first = plan(free, start, goal, PlannerConfig(stop="first", alpha=3, generations=8, population=20))
    assert first.config.stop == "first" and validate_path(free, first.path) and first.length >= optimum - 1e-9
    forward = plan(free, start, goal, PlannerConfig(monotone=True, refine=False, seed_fraction=0.0,
                                                    generations=8, population=30), seed=2)
    assert forward.feasible and validate_path(free, forward.path)
    # Only edges that go forward in the sorted source-goal frame: x grows along the path here.
    assert np.all(np.diff(forward.path[:, 0]) > 0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["switchback", "maze"])
def test_the_paper_s_ea_alone_finds_no_path_where_the_readme_says(name):
    result = plan(GridMap(free=paper_map(name)), config=PlannerConfig(seed_fraction=0.0, refine=False), seed=0)
    assert not result.feasible and result.history and max(r.feasible_share for r in result.history) == 0


def test_without_legs_beta_grows_to_beta_max_and_the_seed_path_is_the_fallback():
    free = paper_map("maze")
    result = plan(free, config=PlannerConfig(legs=False, beta_max=20, generations=3, population=10), seed=0)
    assert result.beta == 20 and result.legs == 0 and validate_path(free, result.path)
    assert any("more than beta_max = 20" in note for note in result.notes)
    no_growth = plan(free, config=PlannerConfig(legs=False, grow_beta=False, generations=3, population=10), seed=0)
    assert no_growth.beta == 5 and no_growth.feasible   # the seed path, refined


def test_a_leg_wise_run_starts_again_from_a_new_seed_after_update_map():
    free = paper_map("switchback").copy()
    planner = Planner(free, config=PlannerConfig(generations=15, stall=0))   # no holes: else one generation
    for _ in range(2):
        planner.step()
    assert planner.strategy.individuals_per_leg == 24
    changed = free.copy()
    changed[300:320, 400:420] = False   # a new obstacle
    planner.update_map(changed)
    result = planner.run()
    assert result.feasible and validate_path(changed, result.path)
    assert sum("evolved in legs of 8" in note for note in result.notes) == 2   # the first run's and the restart's


@pytest.mark.slow
@pytest.mark.parametrize("replanner", ["scratch", "grid"])
def test_the_baseline_re_planners_drive_the_crossing_without_contact(tmp_path, replanner):
    image = np.full((100, 200), 255, np.uint8)
    image[0:6, :] = image[94:, :] = 0
    cv2.imwrite(str(tmp_path / "corridor.png"), image)
    (tmp_path / "s.toml").write_text('map = "corridor.png"\nstart = [10, 50]\ngoal = [189, 50]\n[robot]\n'
                                     'radius = 3.0\nspeed = 50.0\n[sim]\ndt = 0.05\ntime_limit = 20.0\n'
                                     '[[obstacles]]\nshape = "disc"\nradius = 8.0\npath = [[100, 12], [100, 88]]\n'
                                     'speed = 40.0\nphase = 0.6\n')
    done = run_app("--scenario", tmp_path / "s.toml", "--replan", replanner, "--metrics", tmp_path / "m.json",
                   "--out", tmp_path / "s.rrd")
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "m.json").read_text())
    assert metrics["replanner"] == replanner and metrics["reached"] and metrics["collisions"] == 0
    # The independent check: the robot disc against the disc, sampled every 1 ms along the run.
    from mnhs_taichi.sim import load_scenario

    obstacle = load_scenario(tmp_path / "s.toml").obstacles[0]
    trajectory = np.asarray(metrics["trajectory"])
    times = np.arange(0, trajectory[-1, 0], 0.001)
    robot = np.stack([np.interp(times, trajectory[:, 0], trajectory[:, k]) for k in (1, 2)], axis=1)
    assert obstacle_gap("disc", obstacle.position(times), 8.0, 3.0, robot).min() > -1e-6
    assert path_length(trajectory[:, 1:]) >= 179.0 - 1e-6


def test_a_failed_atomic_write_leaves_nothing_behind(tmp_path):
    (tmp_path / "target").mkdir()   # os.replace cannot put a file over a folder
    with pytest.raises(OSError):
        write_atomic(tmp_path / "target", "text")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["target"]


def test_speed_in_metres_per_second_is_the_replay_s_speed(tmp_path):
    from rrd import component, read_recording

    out = tmp_path / "lab.rrd"
    done = run_app("--map", "maps/lab.yaml", "--start-m", "-4.5,3.0", "--goal-m", "4.5,-3.0", "--speed-m", 2.0,
                   "--population", 20, "--generations", 5, "--out", out, "--quiet")
    assert done.returncode == 0, done.stderr
    final = np.asarray(component(out, "/map/final/path", "LineStrips2D:strips")[0][0], dtype=np.float64)
    arrival = read_recording(out)["/map/robot"]["timelines"]["sim_time"][-1] * 1e-9
    assert arrival == pytest.approx(path_length(final) * 0.05 / 2.0, abs=1e-6)   # metres / (m/s); lab.yaml: 0.05 m/px
    assert load_map("maps/lab.yaml").resolution == 0.05


def test_the_planner_options_of_the_command_line_reach_the_run(block_map, tmp_path):
    from rrd import component

    out = tmp_path / "o.rrd"
    done = run_app("--map", block_map, "--stop", "first", "--monotone", "--seed-fraction", 0, "--no-grow-beta",
                   "--beta-max", 9, "--beta", 4, "--no-legs", "--generations", 3, "--population", 10, "--out", out,
                   "--quiet")
    assert done.returncode in (0, 1), done.stderr
    text = component(out, "/config", "TextDocument:text")[0][0]
    config = json.loads(text.split("```json\n")[1].split("\n```")[0])
    assert (config["stop"], config["monotone"], config["seed_fraction"]) == ("first", True, 0.0)
    assert (config["grow_beta"], config["beta_max"], config["legs"]) == (False, 9, False)
    assert config["effective"] == {"beta": 4, "generations": 3, "population": 10, "leg_wise": False}   # not grown
