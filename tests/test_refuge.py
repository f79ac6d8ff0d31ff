"""Out of the way (issue 23): which obstacles threaten the robot, against a dense sampling of their
courses; the refuge, against a breadth-first search of its own; and the shipped corridor, where a
walker as wide as the corridor comes at the robot, reached without contact by every re-planner on
seeds where the robot used to be cornered."""

import math

import numpy as np
import pytest
from conftest import PROJECT, reachable_cells

from mnhs_taichi.problem import Problem
from mnhs_taichi.sim.config import SimConfig
from mnhs_taichi.sim.occupancy import Occupancy
from mnhs_taichi.sim.refuge import courses, refuge, threats
from mnhs_taichi.sim.world import Sensed, zones

MARGIN = SimConfig().margin


def discs(centre, velocity, rho) -> Sensed:
    centre, velocity = np.asarray(centre, float).reshape(-1, 2), np.asarray(velocity, float).reshape(-1, 2)
    return Sensed(centre, velocity, np.zeros_like(centre), np.asarray(rho, float), np.hypot(*velocity.T))


def test_threats_are_the_obstacles_whose_course_passes_the_robot():
    rng = np.random.default_rng(5)
    n, reach, radius = 400, 300.0, 4.0
    sensed = discs(rng.uniform(0, 200, (n, 2)), rng.normal(0, 30, (n, 2)) * (rng.random((n, 1)) > 0.1),
                   rng.uniform(2, 20, n))
    position = np.array([100.0, 100.0])
    got = threats(sensed, position, radius, MARGIN, reach)
    s = np.linspace(0.0, 1.0, 30001)
    checked = 0
    for k in range(n):
        speed = float(np.hypot(*sensed.velocity[k]))
        if speed == 0:
            assert not got[k]   # a standing obstacle runs no course
            continue
        course = sensed.centre[k] + s[:, None] * sensed.velocity[k] * (reach / speed)
        gap = float(np.hypot(*(course - position).T).min()) - (sensed.rho[k] + radius + MARGIN)
        if abs(gap) > 0.02:   # 30,001 samples of at most 300 px: within 0.01 px of the course
            assert got[k] == (gap < 0), k
            checked += 1
    assert checked > 350 and 10 < got.sum() < n - 10


def pocket_corridor() -> np.ndarray:
    """A corridor 24 px high across a 240 x 80 map at y = 40..64, a pocket 20 x 16 px above it at
    x = 110..130."""
    free = np.zeros((80, 240), dtype=bool)
    free[40:64, :] = True
    free[24:40, 110:130] = True
    return free


def course_gap(point, centre, velocity, reach) -> float:
    """px from ``point`` to the segment ``centre`` .. ``centre`` + ``reach`` px along ``velocity``."""
    ahead = np.asarray(velocity, float) / math.hypot(*velocity)
    along = min(max(float(np.subtract(point, centre) @ ahead), 0.0), reach)
    return math.hypot(*(np.subtract(point, centre) - along * ahead))


@pytest.mark.parametrize("robot_x", [60.5, 200.5])
def test_the_refuge_is_the_nearest_reachable_cell_off_the_walkers_course(taichi_cpu, robot_x):
    free, radius = pocket_corridor(), 3.0
    walker = discs([[230.0, 52.0]], [[-20.0, 0.0]], [9.0])   # as wide as the corridor, coming at the robot
    static = Problem.build(free, radius, (int(robot_x), 52), (5, 52))
    zone = zones(walker, SimConfig().replan_every, MARGIN)
    grids = Occupancy(static, keep_clear=radius + 5.0).at(zone, (robot_x, 52.5))
    problem = static.regridded(*grids).moved((robot_x, 52.5))
    route = refuge(problem, walker, MARGIN)
    assert route is not None and problem.retargeted(route[-1]).accepts(route)
    assert np.array_equal(route[0], problem.source)
    end = route[-1]
    reach = math.hypot(*free.shape)
    off = walker.rho[0] + radius + MARGIN
    assert course_gap(end, walker.centre[0], walker.velocity[0], reach) >= off   # off its course
    assert not threats(walker, end, radius, MARGIN, reach).any()
    assert 110 <= end[0] <= 130 and end[1] < 40   # the only place off it: the pocket
    # No cell the robot can reach is nearer and clear of the course as drawn: copies of the walker
    # along it, each grown by half their spacing, blocking a cell whose square comes within the
    # robot's radius and a diagonal (its centre half a diagonal farther).
    widest = courses(walker, reach, MARGIN).rho.max() + radius + 1.5 * math.sqrt(2.0) + 1e-9
    distance = math.dist(end, problem.source)
    for x, y in reachable_cells(problem.grown, tuple(problem.start)):
        if math.dist((x + 0.5, y + 0.5), problem.source) < distance - 1e-9:
            gap = course_gap((x + 0.5, y + 0.5), walker.centre[0], walker.velocity[0], reach)
            assert gap < widest, (x, y)


def test_no_refuge_when_nothing_comes_at_the_robot_or_a_step_aside_will_do(taichi_cpu):
    free, radius = pocket_corridor(), 3.0
    problem = Problem.build(free, radius, (150, 52), (5, 52)).moved((150.5, 52.5))
    for walker in (discs([[200.0, 52.0]], [[20.0, 0.0]], [9.0]),    # walking away
                   discs([[200.0, 52.0]], [[0.0, 0.0]], [9.0]),     # standing
                   discs([[60.0, 10.0]], [[0.0, 30.0]], [4.0])):    # crossing the corridor elsewhere
        assert not threats(walker, problem.source, radius, MARGIN, 300.0).any()
        assert refuge(problem, walker, MARGIN) is None
    # Under the pocket, the walker coming: the controller's step aside takes the robot into it.
    below = Problem.build(free, radius, (120, 52), (5, 52)).moved((120.5, 52.5))
    coming = discs([[230.0, 52.0]], [[-20.0, 0.0]], [9.0])
    assert threats(coming, below.source, radius, MARGIN, 300.0).all()
    assert refuge(below, coming, MARGIN) is None


@pytest.mark.slow
@pytest.mark.parametrize("replanner,seed", [("warm", 2), ("grid", 9), ("dstar", 11)])
def test_the_corridor_is_passed_from_the_pocket(taichi_cpu, replanner, seed):
    """Seeds where the robot was cornered before it went out of the way (D* Lite's seed 11 met the
    walker): every re-planner now reaches the goal, the whole run checked exactly."""
    from mnhs_taichi.sim import Simulation, load_scenario

    scenario = load_scenario(PROJECT / "maps" / "scenarios" / "corridor.toml")
    sim = Simulation(scenario, replanner=replanner, seed=seed)
    result = sim.run()
    assert result.reached and result.contacts == []
    assert any("out of the way" in text for _, text in result.events)
    y = result.trajectory[:, 2]
    assert y.min() < 480   # it went into the pocket (the corridor is y = 480..520)
