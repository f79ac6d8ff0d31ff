"""Moving obstacles (issue 13): the engine's warm re-plan hooks, the planning grids, the controller
against hand-made cases, a short simulation checked by dense sampling, and its metrics and recording."""

import itertools
import json
import math

import cv2
import numpy as np
import pytest
from cli import run_app
from rrd import read_recording
from conftest import obstacle_gap

from mnhs_taichi import PlannerConfig
from mnhs_taichi.sim.collision import map_contact, obstacle_contact
from mnhs_taichi.events import PlanStatus
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.maps.grid import clearance, inflate
from mnhs_taichi.engine.planner import Planner
from mnhs_taichi.sim.scenario import Obstacle, Robot
from mnhs_taichi.problem import Problem
from mnhs_taichi.sim.config import SimConfig
from mnhs_taichi.sim.controller import choose_move
from mnhs_taichi.sim.occupancy import Occupancy
from mnhs_taichi.sim.replanners import detours
from mnhs_taichi.sim.world import sense, shifted, zones

MARGIN = SimConfig().margin

CROSSING = """
map = "{map}"
start = [10, 50]
goal = [189, 50]

[robot]
radius = 3.0
speed = 50.0

[sim]
dt = 0.05
time_limit = 20.0
seed = 0

[[obstacles]]
shape = "disc"
radius = 8.0
path = [[100, 12], [100, 88]]
speed = 40.0
phase = 0.6

[[obstacles]]
shape = "box"
size = [10, 6]
path = [[150, 20], [150, 80]]
speed = 25.0
"""


def open_map(width=200, height=100) -> np.ndarray:
    return np.ones((height, width), dtype=bool)


def disc(path, speed=0.0, radius=5.0, mode="pingpong", phase=0.0) -> Obstacle:
    return Obstacle(shape="disc", path=np.asarray(path, dtype=np.float64), speed=speed, radius=radius, mode=mode,
                    phase=phase)


# --- the engine's warm re-plan hooks ---

def test_update_map_takes_a_grown_grid_and_reseed_false_skips_the_seed_search(taichi_cpu):
    free = open_map()
    planner = Planner(free, (10, 50), (189, 50), PlannerConfig(population=10, generations=2, radius=2.0), rng=0)
    assert planner.run().feasible
    wall = free.copy()
    wall[:, 98:102] = False   # no way through now
    grown = inflate(wall, 2.0)
    seed_time = planner.timings["seed"]
    planner.update_map(wall, grown=grown, reseed=False)
    assert np.array_equal(planner.free, grown) and not planner.reachable
    planner.extend(1)
    result = planner.result()
    assert result.status is PlanStatus.NO_PATH and planner.timings["seed"] == seed_time
    with pytest.raises(ValueError, match="grown grid"):
        planner.update_map(wall, grown=grown[:10])


def test_a_suggested_route_is_held_by_the_population(taichi_cpu):
    free = open_map()
    free[20:100, 90:110] = False          # a wall from the bottom; the way is over its top
    start, goal = (10, 90), (189, 90)
    config = PlannerConfig(population=12, generations=1, seed_fraction=0.0, beta=4)
    around = np.array([[10.5, 90.5], [89.9, 19.9], [110.1, 19.9], [189.5, 90.5]])
    assert validate_path(free, around)
    planner = Planner(free, start, goal, config, rng=3)
    planner.suggest(around)
    planner.step()
    result = planner.result(refine=False)
    # MNHS on the suggested individual's graph finds at worst the suggested route itself.
    assert result.feasible and result.length <= path_length(around) + 1e-9
    with pytest.raises(ValueError, match="two ends"):
        planner.suggest(around[:1])


# --- the planning grids ---

def test_the_grown_grid_blocks_all_that_inflating_the_zones_would(taichi_cpu):
    rng = np.random.default_rng(1)
    static = open_map(160, 120)
    static[40:60, 30:90] = False
    radius = 2.5
    obstacles = [disc([[40, 90], [120, 90]], 30.0, 6.0), disc([[100, 20]], 0.0, 4.0),
                 Obstacle(shape="box", path=np.array([[70.0, 70.0], [70.0, 110.0]]), speed=20.0, size=(12.0, 5.0))]
    occupancy = Occupancy(Problem.build(static, radius, (12, 100)), keep_clear=6.0)
    for t in rng.uniform(0, 5, size=4):
        position = np.array([12.3, 100.7])
        zone = zones(sense(obstacles, t), 0.25, MARGIN)
        free, grown, field = occupancy.at(zone, position)
        reference = inflate(free, radius)
        carved = np.zeros_like(free)
        x, y = int(position[0]), int(position[1])
        carved[y - 1:y + 2, x - 1:x + 2] = True
        assert not np.any(grown & ~reference & ~carved)
        # The clearance field handed to the kernel never overstates the exact one.
        assert np.all(field <= clearance(grown) + 1e-4)
        # Every zone's own centre is blocked in both grids (none is near the robot).
        for centre in zone.centre:
            cx, cy = int(centre[0]), int(centre[1])
            if 0 <= cx < 160 and 0 <= cy < 120:
                assert not free[cy, cx] and not grown[cy, cx]


def test_zones_cover_the_predicted_sweep():
    moving = disc([[20, 50], [180, 50]], 60.0, 7.0)
    zone = zones(sense([moving], 0.0), 0.5, MARGIN)
    for s in np.linspace(0.0, 0.5, 101):
        centre = moving.position(s)
        # The whole disc at time s lies inside one of the zone's shapes.
        assert np.any(np.hypot(*(zone.centre - centre).T) + moving.radius <= zone.rho - MARGIN + 1e-9)


def test_detours_go_round_each_zone_on_both_sides():
    plan = np.array([[10.0, 50.0], [190.0, 50.0]])
    zone = zones(sense([disc([[100, 52]], 0.0, 8.0), disc([[150, 90]], 0.0, 5.0)], 0.0), 0.25, MARGIN)
    ways = detours(plan, zone, radius=3.0)
    assert len(ways) == 1   # the second disc is clear of the plan
    way = ways[0]
    assert np.array_equal(way[0], plan[0]) and np.array_equal(way[-1], plan[-1]) and len(way) == 6
    added = way[1:-1]
    assert np.all(np.hypot(*(added - [100.0, 52.0]).T) > zone.rho[0] + 3.0)   # outside the zone grown
    assert (added[:, 1] > 52).sum() == 2 and (added[:, 1] < 52).sum() == 2   # two on either side


def test_another_seed_shifts_the_traffic_reproducibly(tmp_path):
    from mnhs_taichi.sim.scenario import load_scenario

    (tmp_path / "s.toml").write_text(CROSSING.format(map="x.png"))
    scenario = load_scenario(tmp_path / "s.toml")
    assert shifted(scenario, scenario.seed) is scenario
    one, again, other = shifted(scenario, 5), shifted(scenario, 5), shifted(scenario, 6)
    assert [o.phase for o in one.obstacles] == [o.phase for o in again.obstacles] != [o.phase for o in other.obstacles]
    for before, after in zip(scenario.obstacles, one.obstacles, strict=True):
        assert before.phase <= after.phase < before.phase + before.period / before.speed
        assert np.array_equal(before.path, after.path) and before.speed == after.speed


# --- the controller, hand-made cases ---

ROBOT = Robot(radius=3.0, speed=50.0)


def test_in_open_space_the_robot_drives_the_plan_at_top_speed():
    plan = np.array([[10.0, 50.0], [190.0, 50.0]])
    move = choose_move(plan[0], plan, sense([], 0.0), open_map(), ROBOT, 0.05)
    assert move.kind == "drive" and move.safe
    assert np.allclose(move.point, [12.5, 50.0]) and np.allclose(move.plan[0], move.point)


def test_a_disc_coming_head_on_is_avoided_and_no_move_enters_where_it_can_be():
    plan = np.array([[100.0, 50.0], [190.0, 50.0]])
    head_on = disc([[130, 50], [10, 50]], 40.0, 8.0)
    sensed = sense([head_on], 0.0)
    move = choose_move(plan[0], plan, sensed, open_map(), ROBOT, 0.05)
    assert move.kind not in ("drive", "slow")
    # Wherever the disc goes within the tick, the move stays clear of it (the exact check of
    # collision.py against the disc grown by the distance it can cover).
    reach = Obstacle(shape="disc", path=head_on.position(0.0)[None], radius=8.0 + 40.0 * 0.05)
    assert math.isinf(obstacle_contact(plan[0], move.point, 0.0, 0.05, ROBOT.radius, reach))
    far = disc([[180, 50], [190, 50]], 5.0, 4.0)
    assert choose_move(plan[0], plan, sense([far], 0.0), open_map(), ROBOT, 0.05).kind == "drive"


def test_the_robot_slows_or_waits_for_a_disc_crossing_ahead():
    plan = np.array([[80.0, 50.0], [190.0, 50.0]])
    crossing = disc([[100, 10], [100, 90]], 40.0, 8.0, phase=0.75)   # at (100, 40), heading down
    move = choose_move(plan[0], plan, sense([crossing], 0.0), open_map(), ROBOT, 0.05)
    assert move.kind in ("slow", "wait")
    # Independently of the controller's own verdict: the exact contact check of the tick it chose
    # finds no contact, and driving on at top speed would have met the disc within a second.
    assert obstacle_contact(plan[0], move.point, 0.0, 0.05, ROBOT.radius, crossing) == math.inf
    ahead = plan[0] + np.array([ROBOT.speed * 1.0, 0.0])
    assert math.isfinite(obstacle_contact(plan[0], ahead, 0.0, 1.0, ROBOT.radius, crossing))


def test_a_drive_round_a_corner_never_cuts_into_the_wall():
    free = open_map()
    free[0:40, 60:100] = False
    corner = np.array([59.0 - 3.0, 40.0 + 3.0])   # the robot's centre goes round the wall's corner
    plan = np.array([[corner[0] - 1.0, corner[1] - 1.5], corner + [0.001, 0.001], [190.0, 60.0]])
    move = choose_move(plan[0], plan, sense([], 0.0), free, ROBOT, 0.05)
    assert math.isinf(map_contact(free, plan[0], move.point, 0.0, 0.05, ROBOT.radius))


# --- a short simulation, its metrics and its recording ---

@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scenario")
    image = np.full((100, 200), 255, np.uint8)
    image[0:6, :] = image[94:, :] = 0     # a corridor 88 px high
    cv2.imwrite(str(folder / "corridor.png"), image)
    (folder / "crossing.toml").write_text(CROSSING.format(map="corridor.png"))
    return folder


def dense_gap(trajectory, scenario) -> float:
    """The least robot-to-obstacle gap px over the run, sampled 200 times per tick (an independent
    check of the exact one)."""
    least = math.inf
    for (t0, ax, ay), (t1, bx, by) in itertools.pairwise(trajectory):
        s = np.linspace(0.0, 1.0, 200)
        robot = np.stack([ax + s * (bx - ax), ay + s * (by - ay)], axis=1)
        for ob in scenario.obstacles:
            size = ob.radius if ob.shape == "disc" else ob.size
            gap = obstacle_gap(ob.shape, ob.position(t0 + s * (t1 - t0)), size, scenario.robot.radius, robot)
            least = min(least, float(gap.min()))
    return least


@pytest.mark.slow
def test_a_short_simulation_reaches_the_goal_without_contact(taichi_cpu, crossing):
    from mnhs_taichi.maps import load_map
    from mnhs_taichi.sim.scenario import load_scenario
    from mnhs_taichi.sim import simulate

    scenario = load_scenario(crossing / "crossing.toml")
    grid_map = load_map(scenario.map_path())
    result = simulate(scenario, grid_map, seed=0)
    metrics = result.metrics()
    trajectory = result.trajectory   # the metrics file's copy is rounded to 1e-4
    assert np.allclose(np.asarray(metrics["trajectory"]), trajectory, atol=1e-4)
    assert metrics["reached"] and metrics["collisions"] == 0 and dense_gap(trajectory, scenario) > 0
    # The static optimum is a straight line here: no run can be shorter or faster.
    assert metrics["lower_bound_time"] == pytest.approx((189 - 10) / 50.0, rel=1e-6)
    assert metrics["distance"] >= 179.0 - 1e-6 and metrics["time_to_goal"] >= metrics["lower_bound_time"]
    assert np.allclose(np.diff(trajectory[:, 0]), scenario.dt) and np.allclose(trajectory[0], [0.0, 10.5, 50.5])
    assert np.allclose(trajectory[-1, 1:], [189.5, 50.5])
    steps = np.hypot(*np.diff(trajectory[:, 1:], axis=0).T)
    assert steps.max() <= scenario.robot.speed * scenario.dt + 1e-9   # never above top speed
    assert metrics["replans"] == len(result.replan_ms) > 0 and metrics["replan_ms"]["max"] >= metrics["replan_ms"]["p95"]
    # The same seed gives the same run.
    again = simulate(scenario, grid_map, seed=0)
    assert np.array_equal(again.trajectory, result.trajectory)


def test_with_no_obstacles_the_robot_drives_the_straight_line_at_top_speed(taichi_cpu, crossing):
    from mnhs_taichi.maps import load_map
    from mnhs_taichi.sim.scenario import load_scenario
    from mnhs_taichi.sim import simulate

    assert len(zones(sense([], 0.0), 0.25, MARGIN)) == 0
    (crossing / "empty.toml").write_text(CROSSING.format(map="corridor.png").split("[[obstacles]]")[0])
    scenario = load_scenario(crossing / "empty.toml")
    result = simulate(scenario, load_map(scenario.map_path()))
    metrics = result.metrics()
    # 179 px at 2.5 px a tick: the goal in the 72nd tick, on the straight line all the way.
    assert metrics["reached"] and metrics["collisions"] == 0
    assert metrics["time_to_goal"] == pytest.approx(math.ceil(179 / 2.5) * 0.05)
    assert metrics["collision_check"] == "complete" and metrics["real_time_factor"] > 0
    assert np.allclose(result.trajectory[:, 2], 50.5) and metrics["distance"] == pytest.approx(179.0)


@pytest.mark.slow
def test_the_command_writes_the_metrics_and_a_recording_on_sim_time(crossing, tmp_path):
    out, metrics_file = tmp_path / "run.rrd", tmp_path / "run.json"
    done = run_app("--scenario", crossing / "crossing.toml", "--metrics", metrics_file, "--out", out)
    assert done.returncode == 0, done.stderr
    metrics = json.loads(metrics_file.read_text())
    assert {"scenario", "seed", "reached", "collisions", "time_to_goal", "distance", "lower_bound_time", "replans",
            "replan_ms", "trajectory"} <= set(metrics)
    assert metrics["scenario"] == "crossing" and metrics["reached"] and metrics["collisions"] == 0
    recording = read_recording(out)
    for entity in ("/world/map", "/world/obstacles/discs", "/world/obstacles/boxes", "/world/robot", "/world/plan",
                   "/world/trail", "/events", "/sim/clearance", "/sim/replan_ms"):
        assert entity in recording, entity
    assert recording["/world/map"]["static"]
    ticks = recording["/world/robot"]["timelines"]["sim_time"]
    assert len(ticks) == len(metrics["trajectory"]) and ticks[0] == 0   # every tick from t = 0
    assert ticks[-1] == pytest.approx(metrics["time_to_goal"] * 1e9, rel=1e-6)
    assert recording["__blueprints__"] >= 1


@pytest.mark.parametrize("args,says", [
    (["--scenario", "missing.toml"], "no such file"),
    (["--scenario", "{dir}/crossing.toml", "--map", "maze.png"], "cannot be used together"),
    (["--scenario", "{dir}/crossing.toml", "--population", "10"], "--population: not used with --scenario"),
    (["--scenario", "{dir}/crossing.toml", "--metrics", "{dir}/m.txt"], "must end in .json"),
    (["--scenario", "{dir}/wall.toml"], "start (10,2) is inside an obstacle"),
    (["--scenario", "{dir}/split.toml"], "start and goal are not connected"),
    (["--scenario", "{dir}/crossing.toml", "--metrics", "/sys/m.json"], "cannot write in /sys"),
    (["--metrics", "m.json"], "--metrics needs --scenario"),
])
def test_bad_scenario_runs_are_one_line_exit_2(crossing, args, says):
    (crossing / "wall.toml").write_text(CROSSING.format(map="corridor.png").replace("start = [10, 50]",
                                                                                   "start = [10, 2]"))
    image = np.full((100, 200), 255, np.uint8)
    image[:, 98:102] = 0   # a wall across the whole map
    cv2.imwrite(str(crossing / "split.png"), image)
    (crossing / "split.toml").write_text(CROSSING.format(map="split.png"))
    done = run_app(*[a.format(dir=crossing) for a in args])
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and says in done.stderr, done.stderr


def test_a_simulation_steps_one_tick_at_a_time(taichi_cpu, crossing):
    from mnhs_taichi.sim import SimConfig, Simulation, load_scenario

    scenario = load_scenario(crossing / "crossing.toml")
    sim = Simulation(scenario, config=SimConfig(replan_every=0.5), seed=0)   # its map found from the scenario
    ticks = [sim.step() for _ in range(12)]
    assert [round(t.t, 9) for t in ticks] == [round(0.05 * k, 9) for k in range(1, 13)] and not sim.done
    steps = np.hypot(*np.diff([np.add(scenario.start, 0.5), *[t.position for t in ticks]], axis=0).T)
    assert steps.max() <= scenario.robot.speed * scenario.dt + 1e-9   # never above top speed
    assert all(t.move in ("drive", "slow", "wait", "step aside", "stuck") for t in ticks)
    assert sum(t.replan_ms is not None for t in ticks) >= 1   # a steady re-plan at 0.5 s, at least
    result = sim.result()
    assert result.trajectory.shape == (13, 3) and result.lower_bound_time is None and not result.reached
    while not sim.done:
        sim.step()
    assert sim.result().reached and sim.result().contacts == []


def test_a_much_longer_way_round_waits_while_the_block_is_far_or_for_patience(taichi_cpu, crossing):
    from mnhs_taichi.sim import SimConfig, Simulation, load_scenario

    sim = Simulation(load_scenario(crossing / "crossing.toml"), config=SimConfig(detour_slack=0.05, patience=2.0))
    sim.start()
    here = np.asarray(sim.position, dtype=float)
    plan = np.vstack([here, here + (100.0, 0.0)])               # 100 px ahead
    near = np.vstack([here, here + (50.0, 2.0), here + (100.0, 0.0)])   # 100.08 px: within 5 %
    far = np.vstack([here, here + (50.0, 30.0), here + (100.0, 0.0)])   # 116.6 px: 17 % longer
    assert not sim._waits_for(0.0, plan, near, blocked=True)
    assert sim._waits_for(0.0, plan, far, blocked=False)        # the block beyond the horizon: keep the plan
    assert sim._waits_for(1.0, plan, far, blocked=True)         # within it: wait ...
    assert sim._waits_for(2.9, plan, far, blocked=True)
    assert not sim._waits_for(3.0, plan, far, blocked=True)     # ... for 2 s, then go round
    assert sim._waits_for(3.1, plan, far, blocked=False) and sim._waits_for(3.2, plan, far, blocked=True)  # anew
    sim.stale = True
    assert not sim._waits_for(4.0, plan, far, blocked=True)     # off its plan, the robot takes any way


def test_the_traffic_table_is_what_sensing_says_at_every_tick():
    from conftest import PROJECT

    from mnhs_taichi.sim.scenario import load_scenario
    from mnhs_taichi.sim.world import Traffic, sense

    scenario = load_scenario(PROJECT / "maps" / "scenarios" / "crowd100.toml")
    traffic = Traffic(scenario.obstacles, scenario.dt)
    for tick in (0, 1, 255, 256, 257, 700, 3, 1199):   # across blocks, and back
        table, sensed = traffic.at(tick), sense(scenario.obstacles, tick * scenario.dt)
        for name in ("centre", "velocity", "half", "rho", "speed"):
            assert np.array_equal(getattr(table, name), getattr(sensed, name)), (tick, name)
    assert np.array_equal(Traffic([], 0.1).at(5).centre, np.zeros((0, 2)))


def test_detours_in_a_crowd_are_the_nearest_zones_the_plan_comes_near():
    """``detours`` (zones far from the plan's box dropped first) against the rule applied to every
    zone one at a time: the same detours, in the same order."""
    from mnhs_taichi.geometry.polyline import nearest_segment

    rng = np.random.default_rng(5)
    plan = np.cumsum(rng.uniform(5, 40, (8, 2)), axis=0)
    crowd = [disc([list(rng.uniform(0, 300, 2))], 0.0, float(rng.uniform(1, 6))) for _ in range(300)]
    zone = zones(sense(crowd, 0.0), 0.25, MARGIN)
    expected = []
    reaches = zone.rho + 3.0 + np.hypot(*zone.half.T) + 2.0
    for k in np.argsort(np.hypot(*(zone.centre - plan[0]).T)):
        i, gap = nearest_segment(plan, zone.centre[k])
        if gap < reaches[k] and len(expected) < 4:
            expected.append((k, i))
    ways = detours(plan, zone, radius=3.0)
    assert len(ways) == len(expected) == 4
    for way, (k, i) in zip(ways, expected, strict=True):
        assert np.array_equal(way[:i + 1], plan[:i + 1]) and np.array_equal(way[i + 5:], plan[i + 1:])
        assert np.all(np.hypot(*(way[i + 1:i + 5] - zone.centre[k]).T) > zone.rho[k])
