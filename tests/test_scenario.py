"""Dynamic scenarios (issue 13, first part): the scenario file's checks, the obstacles' motion laws
and the exact continuous collision check against hand-made cases with known first contact."""

import math

import numpy as np
import pytest

from mnhs_taichi.sim.collision import contacts, first_contact, map_contact, obstacle_contact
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


@pytest.mark.parametrize("name", ["crossing", "door", "crowd", "berlin"])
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


def disc_at(x, y, r, **motion):
    path = np.array(motion.pop("path", [[x, y]]), dtype=float)
    return Obstacle(shape="disc", radius=r, path=path, **motion)


def test_head_on_disc_contact_time():
    # Robot (radius 1) from x = 0 to x = 10 in 1 s; a static disc of radius 1 at x = 6: contact at x = 4.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(6, 0, 1)) == pytest.approx(0.4)
    # Passing at exactly the sum of the radii only touches: no collision.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(5, 2, 1)) == math.inf
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(5, 1.999, 1)) < 1.0


def test_a_moving_disc_crossing_the_robots_line():
    # The obstacle comes down x = 5 at 10 px/s from y = 10; the robot waits at (5, 0), radius 1:
    # the disc (radius 1) touches it when its centre reaches y = 2, at t = 0.8.
    ob = disc_at(0, 0, 1, path=[[5, 10], [5, -10]], speed=10.0)
    assert obstacle_contact((5, 0), (5, 0), 0.0, 1.0, 1.0, ob) == pytest.approx(0.8)


def test_a_reflection_inside_the_tick_is_followed():
    # The obstacle runs toward the robot and turns back 3 px short within the tick. The straight line
    # between its positions at the tick's ends would pass through the robot; its true motion never does.
    ob = disc_at(0, 0, 0.5, path=[[0, 0], [6, 0]], speed=10.0)   # at t = 0.6 at x = 6, back at t = 1.2
    robot = (9.5, 0.0)
    assert obstacle_contact(robot, robot, 0.0, 1.2, 0.5, ob) == math.inf
    # One that does reach it: the same with the robot at x = 6.5 - 1e-3 (the radii overlap by 1e-3).
    assert obstacle_contact((6.999, 0), (6.999, 0), 0.0, 1.2, 0.5, ob) == pytest.approx(0.6 - 1e-4, abs=1e-9)


def test_box_faces_and_corners():
    box = Obstacle(shape="box", size=(4.0, 2.0), path=np.array([[10.0, 0.0]]))   # x in [8, 12], y in [-1, 1]
    # Toward the left face, radius 1: contact when the centre is at x = 7.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, box) == pytest.approx(0.7)
    # Diagonally onto the top-left corner (8, -1): along y = x - 9, the distance to the corner is 1
    # at x = 8 - 1/sqrt(2).
    t = obstacle_contact((0, -9), (10, 1), 0.0, 1.0, 1.0, box)
    assert t == pytest.approx((8 - 1 / math.sqrt(2)) / 10)
    # Gliding along the top face at exactly the radius: touching only.
    assert obstacle_contact((0, -2), (20, -2), 0.0, 1.0, 1.0, box) == math.inf


def test_the_static_map_is_checked_with_its_border():
    free = np.ones((10, 10), dtype=bool)
    free[4, 6] = False   # square [6, 7] x [4, 5]
    # Robot radius 0.5 moving right along y = 4.5: contact when its centre reaches x = 5.5.
    assert map_contact(free, (1.0, 4.5), (9.0, 4.5), 0.0, 8.0, 0.5) == pytest.approx(4.5)
    # Along y = 3.5 the disc only touches the square's top edge: no collision.
    assert map_contact(free, (1.0, 3.5), (9.0, 3.5), 0.0, 8.0, 0.5) == math.inf
    # The outside counts as obstacle: a disc of radius 1 at y = 0.9 overlaps the border row.
    assert map_contact(free, (2.0, 0.9), (3.0, 0.9), 0.0, 1.0, 1.0) == 0.0


def test_a_run_reports_each_collision_in_time_order():
    free = np.ones((20, 40), dtype=bool)
    free[9:11, 30] = False
    trajectory = np.array([[0.0, 2.0, 10.0], [1.0, 12.0, 10.0], [2.0, 22.0, 10.0], [3.0, 32.0, 10.0]])
    ob = disc_at(15, 10, 1.0)
    found = contacts(trajectory, 1.0, [ob], free)
    assert [c.what for c in found] == ["obstacle 0", "map"]   # the disc in the second tick only
    assert found[0].time == pytest.approx(1.1) and found[-1].time == pytest.approx(2.7)
    assert first_contact(trajectory, 1.0, [], None) is None


def _gap(shape, centre, size, radius, point):
    """Distance from the robot disc to the obstacle (< 0: overlap); centre, point (..., 2)."""
    offset = np.asarray(point, dtype=float) - centre
    if shape == "disc":
        return np.hypot(offset[..., 0], offset[..., 1]) - size - radius
    d = np.maximum(np.abs(offset) - np.asarray(size) / 2, 0.0)
    return np.hypot(d[..., 0], d[..., 1]) - radius


def test_the_exact_check_agrees_with_dense_sampling():
    rng = np.random.default_rng(13)
    hits = 0
    for _ in range(150):
        shape = ["disc", "box"][rng.integers(2)]
        path = rng.uniform(0, 20, (int(rng.integers(1, 4)), 2))
        extra = {"radius": float(rng.uniform(0.5, 3))} if shape == "disc" else {"size": tuple(rng.uniform(0.5, 4, 2))}
        mode = ["pingpong", "loop"][rng.integers(2)]
        ob = Obstacle(shape=shape, path=path, speed=float(rng.uniform(0, 30)), mode=mode,
                      phase=float(rng.uniform(0, 3)), **extra)
        a, b = rng.uniform(0, 20, 2), rng.uniform(0, 20, 2)
        radius = float(rng.uniform(0, 2))
        t = obstacle_contact(a, b, 0.0, 1.0, radius, ob)
        size = ob.radius if shape == "disc" else ob.size
        times = np.linspace(0.0, 1.0, 4001)
        gaps = _gap(shape, ob.position(times), size, radius, a + times[:, None] * (b - a))
        if (gaps < -1e-9).any():
            assert t <= times[np.argmax(gaps < -1e-9)] + 1e-12   # never later than a sampled overlap
        if math.isfinite(t):
            hits += 1
            at = float(_gap(shape, ob.position(t), size, radius, a + t * (b - a)))
            assert at == pytest.approx(0.0, abs=1e-7) or (t == 0.0 and at < 0)   # first touch, or from the start
    assert 20 < hits < 130
