"""Dynamic scenarios (``sim/scenario.py``): the scenario file's checks and the obstacles' motion laws."""

import math

import numpy as np
import pytest

from mnhs_taichi.sim.collision import obstacle_contact
from mnhs_taichi.sim.scenario import Obstacle, ScenarioError, load_scenario

GOOD = """
map = "complex_1.png"
start = [20, 20]
goal = [979, 979]

[robot]
radius = 5.0
speed = 150.0

[sim]
dt = 0.05
time_limit = 60.0
seed = 3

[[obstacles]]
shape = "disc"
radius = 30.0
path = [[200, 500], [800, 500]]
speed = 100.0
mode = "pingpong"
phase = 1.5

[[obstacles]]
shape = "box"
size = [40, 10]
path = [[100, 100]]
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_good_scenario_loads(tmp_path):
    scenario = load_scenario(write(tmp_path, GOOD, "crossing.toml"))
    assert scenario.name == "crossing" and scenario.map == "complex_1.png"
    assert scenario.start == (20, 20) and scenario.goal == (979, 979)
    assert scenario.robot.radius == 5.0 and scenario.robot.speed == 150.0
    assert (scenario.dt, scenario.time_limit, scenario.seed) == (0.05, 60.0, 3)
    disc, box = scenario.obstacles
    assert disc.shape == "disc" and disc.radius == 30.0 and disc.phase == 1.5
    assert box.shape == "box" and box.size == (40.0, 10.0) and box.speed == 0.0


@pytest.mark.parametrize("edit,field", [
    (lambda t: t.replace('map = "complex_1.png"\n', ""), "map"),
    (lambda t: t.replace("start = [20, 20]", "start = [20.5, 20]"), "start"),
    (lambda t: t.replace("goal = [979, 979]", "goal = [979]"), "goal"),
    (lambda t: t.replace("speed = 150.0", "speed = 0"), "robot.speed"),
    (lambda t: t.replace("radius = 5.0", "radius = -1"), "robot.radius"),
    (lambda t: t.replace("dt = 0.05", 'dt = "fast"'), "sim.dt"),
    (lambda t: t.replace("dt = 0.05", "dt = 100.0"), "sim.dt"),
    (lambda t: t.replace("time_limit = 60.0", ""), "sim.time_limit"),
    (lambda t: t.replace("seed = 3", "seed = 1.5"), "sim.seed"),
    (lambda t: t.replace('shape = "disc"', 'shape = "star"'), "obstacles[0].shape"),
    (lambda t: t.replace("radius = 30.0\n", ""), "obstacles[0].radius"),
    (lambda t: t.replace("path = [[200, 500], [800, 500]]", "path = []"), "obstacles[0].path"),
    (lambda t: t.replace("[800, 500]", "[800]"), "obstacles[0].path[1]"),
    (lambda t: t.replace('mode = "pingpong"', 'mode = "bounce"'), "obstacles[0].mode"),
    (lambda t: t.replace("speed = 100.0", "speed = -5"), "obstacles[0].speed"),
    (lambda t: t.replace("size = [40, 10]", "size = [40, 0]"), "obstacles[1].size"),
    (lambda t: t.replace("size = [40, 10]", "colour = 3"), "obstacles[1].colour"),
    (lambda t: "extra = 1\n" + t, "extra"),
    (lambda t: t.replace("radius = 5.0", "raduis = 5.0"), "robot.raduis"),   # a misspelt key is not ignored
    (lambda t: t.replace("dt = 0.05", "dt = 0.05\nticks = 9"), "sim.ticks"),
])
def test_a_bad_field_is_named_in_one_line(tmp_path, edit, field):
    path = write(tmp_path, edit(GOOD))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {field}") and "\n" not in message


@pytest.mark.parametrize("name", ["crossing", "door", "crowd", "berlin", "corridor", "crowd100", "crowd1000", "city"])
def test_the_shipped_scenarios_load_on_their_maps(name):
    from conftest import PROJECT

    from mnhs_taichi import load_map

    scenario = load_scenario(PROJECT / "maps" / "scenarios" / f"{name}.toml")
    grid_map = load_map(scenario.map_path(PROJECT / "maps"))
    for x, y in (scenario.start, scenario.goal):
        assert grid_map.free[y, x]
    assert scenario.obstacles and all(ob.speed > 0 for ob in scenario.obstacles)
    # The robot does not start inside an obstacle.
    start = np.add(scenario.start, 0.5)
    assert all(obstacle_contact(start, start, 0.0, 0.0, scenario.robot.radius, ob) == math.inf
               for ob in scenario.obstacles)


def test_a_missing_or_broken_file_is_bad_input(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "none.toml")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, "map = [unclosed"))


def test_pingpong_runs_to_the_end_and_back_at_constant_speed():
    ob = Obstacle(shape="disc", radius=1.0, path=np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]]), speed=2.0)
    # Route length 15: out in 7.5 s, back in another 7.5 s, period 15 s.
    assert np.allclose(ob.position([0.0, 2.5, 6.0, 7.5, 9.0, 15.0, 16.0]),
                       [[0, 0], [5, 0], [10, 2], [10, 5], [10, 2], [0, 0], [2, 0]])
    assert np.allclose(ob.velocity([1.0, 6.0, 9.0, 14.0]), [[2, 0], [0, 2], [0, -2], [-2, 0]])
    assert np.allclose(ob.turns(0.0, 20.0), [5.0, 7.5, 10.0, 15.0])   # vertices out, the end, back, the start


def test_loop_wraps_around_the_closed_polygon_and_phase_is_a_head_start():
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    ob = Obstacle(shape="box", size=(1.0, 1.0), path=square, speed=1.0, mode="loop", phase=3.0)
    assert ob.length == 16.0 and ob.period == 16.0
    assert np.allclose(ob.position([0.0, 1.0, 13.0, 14.0]), [[3, 0], [4, 0], [0, 0], [1, 0]])
    assert np.allclose(ob.velocity(2.0), [0, 1])
    assert np.allclose(ob.turns(0.0, 9.0), [1.0, 5.0])


def test_a_single_point_is_static():
    ob = Obstacle(shape="disc", radius=2.0, path=np.array([[5.0, 6.0]]), speed=10.0)
    assert np.allclose(ob.position([0.0, 7.3]), [[5, 6], [5, 6]]) and np.allclose(ob.velocity(1.0), [0, 0])
    assert len(ob.turns(0.0, 100.0)) == 0
