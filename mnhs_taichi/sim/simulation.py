"""A robot driving a scenario among moving obstacles, re-planning as it goes, one tick per
:meth:`Simulation.step` (SPEC, "Dynamic scenarios").

Before t = 0 the robot plans on the static map (the fused planner, seeded and refined). Then, each
tick of ``dt`` s:

1. **Sense** (``world.py``). The obstacles move; the robot senses each one's position and velocity.
2. **Re-plan** when ``replan_every`` s have passed, when the next ``horizon`` s of the plan cross an
   obstacle's *zone* (where it will be before the next steady re-plan if it holds its velocity), or
   when the robot has left its plan (it stepped aside). The grids are redrawn (``occupancy.py``):
   the static problem's, with each zone drawn in analytically, already grown, and the clearance
   field lowered there; the robot's own surroundings are left to the controller. The re-planner
   (``replanners.py``: warm, scratch or grid) gets them as one problem. When it finds no way and an
   obstacle comes at the robot down a passage it fills, the robot goes out of its way
   (``refuge.py``). A robot that stepped aside and finds no new plan rejoins its old route when the
   segment back to it keeps clear of the static map (the controller sees to the obstacles).
3. **Drive** (``controller.py``): the first safe move of drive, slow, wait, step aside.

After the run, ``collision.contacts`` checks the whole trajectory exactly against the true motion:
that is the ``collisions`` of the metrics, never an estimate. The caller drives the loop
(:meth:`Simulation.run` or its own ``step()`` calls) and passes in the static lower bound when it
wants it in the metrics (:func:`static_optimum`).
"""

import dataclasses
import math
import time
from typing import Protocol

import numpy as np

from mnhs_taichi.events import listens, notify
from mnhs_taichi.geometry import keeps_clearance, path_clearance, path_length
from mnhs_taichi.problem import Problem
from mnhs_taichi.sim.collision import CheckInterrupted, contacts
from mnhs_taichi.sim.config import SimConfig
from mnhs_taichi.sim.controller import choose_move, pieces
from mnhs_taichi.sim.occupancy import Occupancy
from mnhs_taichi.sim.refuge import refuge
from mnhs_taichi.sim.repair import ahead_of
from mnhs_taichi.sim.replanners import make_replanner
from mnhs_taichi.sim.result import SimResult
from mnhs_taichi.sim.scenario import Scenario, check_on_map
from mnhs_taichi.sim.world import Sensed, Traffic, first_contact_with, nearest_gap, shifted, zones


@dataclasses.dataclass(frozen=True)
class Tick:
    """One tick as :meth:`Simulation.step` returns it and the observers see it: the time ``t`` s at
    its end, the robot's ``position`` px then, the obstacles ``sensed`` then, the ``plan`` left to
    drive (None: none), the controller's ``move`` ("drive", "slow", "wait", "step aside", "stuck"),
    the re-plan's latency ms if one ran (else None), and ``clearance``: px from the robot disc to the
    nearest obstacle or wall (capped at 100 px less the radius)."""

    t: float
    position: np.ndarray
    sensed: Sensed
    plan: np.ndarray | None
    move: str
    replan_ms: float | None
    clearance: float


@dataclasses.dataclass(frozen=True)
class SimStart:
    """What the observers get before the first tick: the scenario for this run (its traffic
    shifted for the seed) and the static :class:`~mnhs_taichi.problem.Problem`."""

    scenario: Scenario
    problem: Problem


class SimObserver(Protocol):
    """What a simulation calls; every method is optional."""

    def on_sim_start(self, start: SimStart) -> None: ...
    def on_tick(self, tick: Tick) -> None: ...              # t = 0 first, then every tick
    def on_replan(self, t: float, milliseconds: float) -> None: ...
    def on_event(self, t: float, text: str) -> None: ...    # re-plans, moves, the goal, collisions


def static_optimum(problem: Problem) -> float:
    """The exact any-angle optimum px of ``problem`` with its robot radius and no moving obstacles."""
    from mnhs_taichi.config import PlannerConfig
    from mnhs_taichi.exact import ExactPlanner

    return ExactPlanner(problem, config=PlannerConfig(planner="exact", radius=problem.radius)).run().length


CHECK_AFTER_INTERRUPT = 1.0   # s the collision check may take after an interrupt


class Simulation:
    """One run of ``scenario`` on ``grid_map`` (its map, loaded; None: loaded from the scenario).

    ``config``: the :class:`~mnhs_taichi.sim.config.SimConfig`; ``replanner``: "warm", "scratch" or
    "grid"; ``seed``: the run's seed (None: the scenario's; another one also shifts the traffic,
    ``world.shifted``); ``lower_bound``: the static optimum px for the metrics (None: not given).
    """

    def __init__(self, scenario: Scenario, grid_map=None, config: SimConfig = SimConfig(),  # noqa: B008
                 replanner: str = "warm", seed: int | None = None, observer=None, lower_bound: float | None = None,
                 problem: Problem | None = None):
        from mnhs_taichi.maps import MAPS, load_map

        self.seed = scenario.seed if seed is None else int(seed)
        self.scenario = shifted(scenario, self.seed)
        robot = self.scenario.robot
        planner = dataclasses.replace(config.planner, radius=robot.radius, planner="ea")
        self.config = dataclasses.replace(config, planner=planner)
        grid_map = load_map(scenario.map_path(MAPS)) if grid_map is None and problem is None else grid_map
        self.problem = problem if problem is not None else Problem.build(grid_map, robot.radius, scenario.start,
                                                                         scenario.goal)
        check_on_map(self.scenario, self.problem.shape)
        self.replanner_kind, self.observer, self.lower_bound = replanner, observer, lower_bound
        self.replanner = make_replanner(replanner, self.problem, self.config, self.seed)
        self.ticks = math.floor(self.scenario.time_limit / self.scenario.dt + 1e-9)
        self.tick = 0
        self.t = 0.0
        self.reached = self.interrupted = False
        self.events: list = []
        self._started = False
        self._result: SimResult | None = None

    @property
    def done(self) -> bool:
        return self.reached or self.interrupted or (self._started and self.tick >= self.ticks)

    def start(self, should_stop=None) -> None:
        """The first plan, on the static map (``should_stop`` is polled while it plans)."""
        if self._started:
            return
        self._started = True
        scenario, robot = self.scenario, self.scenario.robot
        notify(self.observer, "on_sim_start", SimStart(scenario, self.problem))
        t0 = time.perf_counter()
        self.occupancy = Occupancy(self.problem, keep_clear=robot.radius + robot.speed * self.config.replan_every)
        self.plan = self.replanner.first(should_stop)
        self.first_ms = (time.perf_counter() - t0) * 1e3
        self._event(0.0, f"first plan ({self.replanner_kind}): " + (
            f"{path_length(self.plan):.1f} px" if self.plan is not None else "no path") + f" in {self.first_ms:.0f} ms")
        self.goal = np.asarray(scenario.goal, dtype=np.float64) + 0.5
        self.position = np.asarray(scenario.start, dtype=np.float64) + 0.5
        self.plans = [(0.0, self.plan)] if self.plan is not None else []
        self.replan_ms: list[float] = []
        self.replans_found = 0
        self.waiting_since = None   # since when a longer way round has not been taken
        self.last_plan, self.stale, self.last_kind, self.hint = 0.0, self.plan is None, "drive", self.plan
        self.refuging = False   # the plan is a way out of an obstacle's course (refuge.py), not to the goal
        self.trajectory = [(0.0, *self.position)]
        self.traffic = Traffic(scenario.obstacles, scenario.dt)
        self.sensed_next = self.traffic.at(0)
        self._tick_event(Tick(0.0, self.position, self.sensed_next, self.plan, "start", None, math.nan))

    def step(self) -> Tick:
        """One tick: sense, re-plan if due, drive. Returns the tick's :class:`Tick`."""
        if self.done:
            raise RuntimeError("the simulation is done: read result()")
        self.start()
        scenario, robot, config = self.scenario, self.scenario.robot, self.config
        t, plan = self.t, self.plan
        sensed = self.sensed_next
        zone = zones(sensed, config.replan_every, config.margin)
        blocked = plan is not None and math.isfinite(first_contact_with(
            zone, pieces(plan, robot.speed, config.horizon), robot.radius, still=True))
        latency = None
        if self.stale or t - self.last_plan >= config.replan_every - 1e-9 or (
                blocked and t - self.last_plan >= config.min_gap - 1e-9):
            latency, plan = self._replan(t, plan, sensed, zone, blocked)
        move = choose_move(self.position, plan, sensed, self.problem.free, robot, scenario.dt, config)
        if move.kind != self.last_kind:
            self._event(t, move.kind + ("" if move.safe else " (no safe move: the latest contact)"))
            self.last_kind = move.kind
        if move.plan is None and plan is not None and len(plan) > 1 and not self.refuging:
            self.hint = np.vstack([move.point, plan[1:]])   # the old route, from where the robot stepped to
        self.plan, self.stale = move.plan, self.stale or move.plan is None
        self.hint = self.plan if self.plan is not None and not self.refuging else self.hint
        self.tick += 1
        self.position, self.t = move.point, self.tick * scenario.dt
        self.trajectory.append((self.t, *self.position))
        self.sensed_next = self.traffic.at(self.tick)
        tick = Tick(self.t, self.position, self.sensed_next, self.plan, move.kind, latency, math.nan)
        self._tick_event(tick)
        if math.dist(self.position, self.goal) < 1e-9:
            self.reached = True
            self._event(self.t, "goal reached")
        return tick

    def _replan(self, t: float, plan, sensed, zone, blocked: bool):
        started = time.perf_counter()
        free, grown, field = self.occupancy.at(zone, self.position)
        problem = self.problem.regridded(free, grown, field).moved(self.position)
        found = self.replanner.again(problem, self.hint, zone, lost=self.stale)
        self.replans_found += found is not None
        away = refuge(problem, sensed, self.config.margin) if found is None else None
        why = "off the plan" if self.stale else "blocked ahead" if blocked else "steady"
        self.replan_ms.append((time.perf_counter() - started) * 1e3)
        notify(self.observer, "on_replan", t, self.replan_ms[-1])
        hint, robot = self.hint, self.scenario.robot
        if found is None and away is None and self.stale and hint is not None and len(hint) > 1:
            back = np.vstack([self.position, hint[1:]])   # the old route, if the robot can rejoin it
            if keeps_clearance(self.problem.free, back[:2], robot.radius):
                found, why = back, why + ", back to the old route"
        if found is not None and self._waits_for(t, plan, found, blocked):
            why, found = why + f", a way {path_length(found):.0f} px long not taken", None
        if found is not None:
            plan, self.stale, self.waiting_since, self.refuging = found, False, None, False
        elif away is not None:
            plan, self.stale, self.refuging = away, False, True
            why += f", no path: out of the way, {path_length(away):.0f} px"
        elif self.stale:
            plan = None
        taken = found is not None or away is not None
        if taken:
            self.plans.append((t, plan))
        answer = f"{path_length(plan):.1f} px" if taken else (
            "no path" + ("" if plan is None else ", keeping the plan"))
        self._event(t, f"re-plan ({why}, {self.replan_ms[-1]:.0f} ms): {answer}")
        self.last_plan = t
        return self.replan_ms[-1], plan

    def _waits_for(self, t: float, plan, found, blocked: bool) -> bool:
        """Keep driving ``plan`` instead of ``found``? Not when the robot is off its plan, nor when
        ``found`` is at most ``detour_slack`` longer than the plan from here. A longer way is left
        while the block is beyond the horizon (the obstacle will most often have moved on before the
        robot gets there), and for ``patience`` s once it is within it (the controller slows or waits);
        an obstacle that stays longer is gone round."""
        config = self.config
        if plan is None or self.stale or self.refuging or len(plan) < 2:
            return False
        if path_length(found) <= (1.0 + config.detour_slack) * path_length(ahead_of(plan, self.position)):
            return False
        if not blocked:
            self.waiting_since = None
            return True
        self.waiting_since = t if self.waiting_since is None else self.waiting_since
        return t - self.waiting_since < config.patience - 1e-9

    def run(self, should_stop=None) -> SimResult:
        """Step to the end; ``should_stop()`` is polled while the first plan is made, before every tick
        and during the collision check, and True ends the run there (not reached; the check of what
        ran then takes at most ``CHECK_AFTER_INTERRUPT`` s more and says how far it got)."""
        self.start(should_stop)
        t0 = time.perf_counter()
        while not self.done:
            if should_stop is not None and should_stop():
                self.interrupted = True
                self._event(self.t, "interrupted")
                break
            self.step()
        self.wall_seconds = time.perf_counter() - t0
        if self.interrupted:   # the check goes on for at most a second more, then says how far it got
            ends = time.perf_counter() + CHECK_AFTER_INTERRUPT
            return self.result(lambda: time.perf_counter() > ends)
        return self.result(should_stop)

    def result(self, should_stop=None) -> SimResult:
        """The run so far, its trajectory checked exactly for collisions (once; ``should_stop`` is
        polled during the check, which then covers the run up to ``checked_until``)."""
        self.start()
        if self._result is not None and self._result.trajectory.shape[0] == len(self.trajectory):
            return self._result
        trajectory = np.asarray(self.trajectory, dtype=np.float64)
        robot = self.scenario.robot
        checked_until = None
        try:
            found = contacts(trajectory, robot.radius, self.scenario.obstacles, self.problem.free, should_stop)
        except CheckInterrupted as stopped:
            found, checked_until = stopped.found, stopped.until
            self.interrupted = True
        for contact in found:
            self._event(contact.time, f"collision with {contact.what}")
        bound = None if self.lower_bound is None else self.lower_bound / robot.speed
        self._result = SimResult(self.scenario, self.replanner_kind, self.seed, self.reached, trajectory, self.plans,
                                 self.replan_ms, self.replans_found, self.first_ms, list(self.events), found, bound,
                                 checked_until=checked_until, wall_seconds=getattr(self, "wall_seconds", None))
        return self._result

    def _event(self, t: float, text: str) -> None:
        self.events.append((t, text))
        notify(self.observer, "on_event", t, text)

    def _tick_event(self, tick: Tick) -> None:
        if not listens(self.observer, "on_tick"):
            return
        nearest = min(nearest_gap(tick.sensed, tick.position),
                      path_clearance(self.problem.free, np.asarray([tick.position]), reach=100.0))
        notify(self.observer, "on_tick", dataclasses.replace(tick, clearance=min(nearest, 100.0) - self.scenario.robot.radius))


def simulate(scenario: Scenario, grid_map=None, config: SimConfig = SimConfig(), replanner: str = "warm",  # noqa: B008
             seed: int | None = None, observer=None, should_stop=None, lower_bound: float | None = None) -> SimResult:
    """``Simulation(...).run(should_stop)``, with the static lower bound computed here when it is not
    given (:func:`static_optimum`)."""
    simulation = Simulation(scenario, grid_map, config, replanner, seed, observer)
    simulation.lower_bound = static_optimum(simulation.problem) if lower_bound is None else lower_bound
    return simulation.run(should_stop)
