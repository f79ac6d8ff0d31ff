"""A robot driving a scenario among moving obstacles, re-planning as it goes (SPEC, "Dynamic scenarios").

Before t = 0 the robot plans on the static map (the fused planner, seeded and refined). Then, each
tick of ``dt`` s:

1. **Sense.** The obstacles move; the robot senses each one's position and velocity (:func:`sense`).
2. **Re-plan** when ``REPLAN_EVERY`` s have passed, when the next ``HORIZON`` s of the plan cross an
   obstacle's *zone* (where it will be before the next steady re-plan if it holds its velocity,
   :func:`zones`), or when
   the robot has left its plan (it stepped aside). The occupancy grid is rebuilt (:class:`Occupancy`):
   the static map, grown by the robot radius once at the start, and each zone drawn in analytically,
   already grown, in a window around it, with the kernel's clearance field updated there as a lower
   bound; the robot's own surroundings are left to the controller.
   How the robot re-plans is the ``replanner``:

   - ``"warm"`` (ours): the same :class:`~mnhs_taichi.planner.Planner` all run long. It keeps its
     population, ``update_map`` with the grids and the robot as its start, gets the plan being
     driven and its :func:`detours` back as individuals (``suggest``), and runs
     ``WARM_GENERATIONS`` more generations; no
     seed search, no refinement. When nothing it finds holds, the robot keeps its plan. After
     ``RESEED_AFTER`` such re-plans in a row (four times as many while it still has a plan to drive),
     one searches for a seed path as a new run would.
   - ``"scratch"``: a new Planner at every re-plan, seeded and refined, as for a new problem.
   - ``"grid"``: 8-connected grid A* (MNHS, alpha = 1) from the robot's cell (the repeated-A* baseline).

   Every plan a re-planner returns has passed the exact check against the static map and the zones
   with the robot radius. A robot that stepped aside and finds no new plan rejoins its old route
   when the segment back to it keeps clear of the static map (the controller sees to the obstacles).
3. **Drive** (:func:`choose_move`). The controller tries, in this order: drive the plan at top speed,
   at half speed, wait, and step aside in one of ``HEADINGS`` directions. A move is *allowed* only if,
   over the tick, the robot disc stays clear of the static map (exact) and of every obstacle wherever
   it can be by the tick's end (its shape grown by its speed times ``dt``: exact, whatever it does).
   It is *safe* if, besides, the robot then goes on (along the plan, or standing after a step aside)
   for ``LOOKAHEAD`` s without meeting any obstacle held at its sensed velocity. The first safe move
   is taken; if none is safe, the allowed one that meets an obstacle latest. So the robot slows
   before a crossing obstacle, waits for a door, and steps out of the way of one coming at it; it
   never moves into where an obstacle can be. Waiting is preferred to stepping aside because it keeps
   the plan; a step aside makes the next tick re-plan from where the robot stands.

After the run, :func:`~mnhs_taichi.collision.contacts` checks the whole trajectory exactly against the
true motion: that is the ``collisions`` of the metrics, never an estimate.
"""

import dataclasses
import itertools
import math
import time

import numpy as np

from mnhs_taichi.collision import box_entry, contacts, map_contact
from mnhs_taichi.config import PlannerConfig
from mnhs_taichi.events import notify
from mnhs_taichi.geometry import keeps_clearance, path_length, validate_path
from mnhs_taichi.grid import inflate
from mnhs_taichi.scenario import Obstacle, Scenario

REPLAN_EVERY = 0.25        # s between two steady re-plans
HORIZON = 1.0              # s of the plan ahead that must stay out of the obstacles' zones
MIN_GAP = 0.1              # s: a blocked plan is re-planned at most this often
LOOKAHEAD = 1.0            # s the controller looks ahead, obstacles held at their sensed velocity
SAFETY = 0.5               # px the controller keeps from where an obstacle can be
MARGIN = 1.0               # px added to every zone
HEADINGS = 16              # directions of a step aside
DETOURS = 4                # detoured copies of the plan handed to a warm re-plan
WARM_GENERATIONS = 1       # generations of a warm re-plan
RESEED_AFTER = 8           # warm re-plans in a row without a path before one may search for a seed
CLEARANCE_CAP = 16.0       # px: the line-of-sight skip field is kept up to this far
# The first plan's (and a scratch re-plan's). One graph per individual (legs=False): the warm
# re-plan hands the plan it drives back with Planner.suggest, which the leg-wise EA does not take.
SIM_CONFIG = PlannerConfig(population=25, generations=20, beta=8, alpha=1, legs=False)
REPLANNERS = ("warm", "scratch", "grid")


@dataclasses.dataclass(frozen=True)
class Sensed:
    """The obstacles as sensed at one moment, one row each: every shape is a rounded box, a core box
    of half size ``half`` (0 for a disc) grown by ``rho`` (a disc's radius, 0 for a box), with its
    ``centre``, ``velocity`` and ``speed`` (constant along its route)."""

    centre: np.ndarray
    velocity: np.ndarray
    half: np.ndarray
    rho: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return len(self.rho)


def sense(obstacles, t: float) -> Sensed:
    """Every obstacle's position and velocity at time t."""
    n = len(obstacles)
    return Sensed(
        centre=np.array([ob.position(t) for ob in obstacles]).reshape(n, 2),
        velocity=np.array([ob.velocity(t) for ob in obstacles]).reshape(n, 2),
        half=np.array([np.asarray(ob.size) / 2.0 if ob.shape == "box" else (0.0, 0.0) for ob in obstacles]).reshape(n, 2),
        rho=np.array([ob.radius if ob.shape == "disc" else 0.0 for ob in obstacles]),
        speed=np.array([ob.speed for ob in obstacles]))


def zones(sensed: Sensed, horizon: float) -> Sensed:
    """Where each obstacle will be over the next ``horizon`` s if it holds its velocity, as still
    shapes: copies of it at points along that sweep, spaced by at most its inscribed radius and each
    grown by half a spacing (and ``MARGIN``), so together they cover the swept shape."""
    rows = []
    for k in range(len(sensed)):
        sweep = sensed.velocity[k] * horizon
        length = float(np.hypot(*sweep))
        inner = max(sensed.rho[k] + float(sensed.half[k].min()), 2.0)
        count = 1 + math.ceil(length / inner) if length > 0 else 1
        for f in np.linspace(0.0, 1.0, count) if count > 1 else [0.0]:
            rows.append((sensed.centre[k] + f * sweep, sensed.half[k],
                         sensed.rho[k] + MARGIN + (length / (count - 1) / 2.0 if count > 1 else 0.0), sensed.speed[k]))
    return Sensed(centre=np.array([r[0] for r in rows]).reshape(-1, 2), velocity=np.zeros((len(rows), 2)),
                  half=np.array([r[1] for r in rows]).reshape(-1, 2), rho=np.array([r[2] for r in rows], dtype=float),
                  speed=np.array([r[3] for r in rows], dtype=float))


def first_contact_with(sensed: Sensed, pieces, radius: float, grow=0.0, still: bool = False) -> float:
    """The first time s >= 0 at which the robot disc meets a sensed obstacle grown by ``grow`` px
    (one number or one per obstacle), inf if never. ``pieces``: (s0, s1, a, b), the robot moving
    straight from a at s0 to b at s1; obstacles move on at their velocity, or stand (``still``)."""
    if not len(sensed):
        return math.inf
    velocity = np.zeros_like(sensed.velocity) if still else sensed.velocity
    for s0, s1, a, b in pieces:
        duration = s1 - s0
        step = (np.asarray(b) - a) / duration if duration > 0 else np.zeros(2)
        r0 = np.asarray(a) - (sensed.centre + velocity * s0)
        s = box_entry(r0, step - velocity, sensed.half, sensed.rho + radius + grow, duration)
        if math.isfinite(s):
            return s0 + s
    return math.inf


def along(path: np.ndarray, distance: float) -> tuple[np.ndarray, int]:
    """The point at arc length ``distance`` along the polyline and the index of the first vertex
    after it (len(path) when the point is the end)."""
    steps = np.hypot(*np.diff(path, axis=0).T)
    cumulative = np.concatenate([[0.0], np.cumsum(steps)])
    if distance >= cumulative[-1]:
        return path[-1].copy(), len(path)
    k = int(np.searchsorted(cumulative, distance, side="right"))
    return path[k - 1] + (path[k] - path[k - 1]) * (distance - cumulative[k - 1]) / steps[k - 1], k


def _pieces(path: np.ndarray, speed: float, duration: float):
    """The robot driving ``path`` at ``speed`` for ``duration`` s (standing at its end after), as
    (s0, s1, a, b) pieces."""
    out, s = [], 0.0
    for a, b in itertools.pairwise(path):
        if s >= duration:
            break
        length = float(np.hypot(*(b - a)))
        if length == 0:
            continue
        s1 = s + length / speed
        if s1 > duration:
            b, s1 = a + (b - a) * (duration - s) / (s1 - s), duration
        out.append((s, s1, a, b))
        s = s1
    if s < duration:
        out.append((s, duration, path[-1] if not out else out[-1][3], path[-1] if not out else out[-1][3]))
    return out


@dataclasses.dataclass(frozen=True)
class Move:
    """One tick's move: to ``point``, the plan left from there (None: off the plan), and ``kind``."""

    point: np.ndarray
    plan: np.ndarray | None
    kind: str
    safe: bool


def choose_move(position, plan, sensed: Sensed, static: np.ndarray, robot, dt: float) -> Move:
    """The controller: the first safe move of drive, slow, wait, step aside (see the module), else the
    allowed one that meets an obstacle latest, else wait."""
    radius, speed = robot.radius, robot.speed
    position = np.asarray(position, dtype=np.float64)
    reach = sensed.speed * dt + SAFETY   # wherever each obstacle can be by the end of the tick

    def allowed(b) -> bool:   # clear of every obstacle wherever it can be during the tick
        return not math.isfinite(first_contact_with(sensed, [(0.0, dt, position, b)], radius, reach, still=True))

    candidates = []
    if plan is not None and len(plan) > 1:
        for kind, fraction in (("drive", 1.0), ("slow", 0.5)):
            point, k = along(plan, speed * dt * fraction)
            if k > 1 and k < len(plan) + 1 and math.isfinite(map_contact(static, position, point, 0.0, dt, radius)):
                point, k = plan[1].copy(), 2   # cutting the corner would touch the map: stop at it
            rest = np.vstack([point, plan[k:]])
            candidates.append((kind, point, rest, _pieces(np.vstack([position, rest]), speed * fraction,
                                                           LOOKAHEAD)))
    candidates.append(("wait", position, plan, [(0.0, LOOKAHEAD, position, position)]))
    ahead = plan[1] - position if plan is not None and len(plan) > 1 else np.zeros(2)
    heading = math.atan2(ahead[1], ahead[0])
    angles = heading + 2 * math.pi * np.arange(HEADINGS) / HEADINGS
    angles = angles[np.argsort(np.abs(np.angle(np.exp(1j * (angles - heading)))), kind="stable")]
    for angle in angles:
        point = position + speed * dt * np.array([math.cos(angle), math.sin(angle)])
        candidates.append(("step aside", point, None, [(0.0, dt, position, point), (dt, LOOKAHEAD, point, point)]))
    # Allowed moves, safe ones first; among the rest the latest predicted contact. The lookahead keeps
    # the tick's reach from every obstacle too, so the next tick still has an allowed move.
    best, best_time, fallback, fallback_time = None, -math.inf, None, -math.inf
    for kind, point, rest, pieces in candidates:
        map_ok = point is position or not math.isfinite(map_contact(static, position, point, 0.0, dt, radius))
        if not map_ok:
            continue
        if allowed(point):
            meets = first_contact_with(sensed, pieces, radius, reach)
            if meets >= LOOKAHEAD:
                return Move(point, rest, kind, True)
            if meets > best_time:
                best, best_time = Move(point, rest, kind, False), meets
        elif best is None:
            meets = first_contact_with(sensed, pieces, radius, SAFETY)
            if meets > fallback_time:
                fallback, fallback_time = Move(point, rest, kind, False), meets
    return best if best is not None else fallback if fallback is not None else Move(position, plan, "stuck", False)


class Occupancy:
    """The planning grids of one scenario: the static map ``static`` (H, W) bool, grown by the robot
    ``radius`` once (exactly, ``grid.inflate``), with each re-plan's obstacle zones drawn in."""

    def __init__(self, static: np.ndarray, radius: float, keep_clear: float):
        from mnhs_taichi.grid import clearance

        self.static = np.asarray(static, dtype=bool)
        self.radius = radius
        self.keep_clear = keep_clear
        self.static_grown = inflate(self.static, radius)
        self.static_clearance = np.minimum(clearance(self.static_grown), CLEARANCE_CAP)
        self.last = (None, None)   # the last grown grid made, and its clearance field

    def sight(self, grown: np.ndarray):
        """A line-of-sight backend on ``grown`` (a planner's sight factory): when ``grown`` is the
        last grid :meth:`at` made, with the clearance field made with it (a lower bound of the exact
        one, capped at ``CLEARANCE_CAP`` px) instead of a distance transform of the whole map."""
        from mnhs_taichi.visibility import TaichiSight

        last, field = self.last
        if last is not None and last.shape == grown.shape and np.array_equal(last, grown):
            return TaichiSight(grown, clearance_field=field)
        return TaichiSight(grown)

    def at(self, zone: Sensed, position) -> tuple[np.ndarray, np.ndarray]:
        """(free, grown): the static map with every shape of ``zone`` (:func:`zones`) blocked, and
        the same grown by the robot radius.

        A cell of ``free`` is blocked when its square meets the zone; one of ``grown`` when it comes
        within radius + sqrt 2 of it, which blocks every cell that growing ``free`` by the radius
        would (a blocked square lies within the zone grown by its diagonal). Zone cells within
        ``keep_clear`` px of the robot ``position`` are left free (there the controller keeps the
        robot clear), and so are the robot's own cell and its neighbours in ``grown``: every plan is
        checked exactly against ``free`` with the radius anyway."""
        free, grown = self.static.copy(), self.static_grown.copy()
        field = self.static_clearance.copy()
        height, width = free.shape
        position = np.asarray(position, dtype=np.float64)
        clear_free, clear_grown = self.keep_clear, self.keep_clear - self.radius - 2.0
        for centre, half, rho in zip(zone.centre, zone.half, zone.rho):
            reach = rho + self.radius + math.sqrt(2.0)   # the zone in ``grown``; ``rho`` in ``free``
            pad = reach + 1.0 + CLEARANCE_CAP
            x0, y0 = np.floor(centre - half - pad).astype(int)
            x1, y1 = np.ceil(centre + half + pad).astype(int)
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
            if x0 >= x1 or y0 >= y1:
                continue
            window = np.s_[y0:y1, x0:x1]
            xs, ys = np.arange(x0, x1, dtype=np.float32) + 0.5, np.arange(y0, y1, dtype=np.float32) + 0.5
            dx = np.maximum(np.abs(xs - centre[0]) - half[0], 0.0)   # cell centre to the zone's core box
            dy = np.maximum(np.abs(ys - centre[1]) - half[1], 0.0)
            # A cell's square meets a zone when the square's nearest point is within its reach.
            to_square = np.square(np.maximum(dx - 0.5, 0.0))[None, :] + np.square(np.maximum(dy - 0.5, 0.0))[:, None]
            blocks_free, blocks_grown = to_square < rho * rho, to_square < reach * reach
            near = np.square(xs - position[0])[None, :] + np.square(ys - position[1])[:, None]
            if near.min() <= clear_free * clear_free:
                blocks_free &= near > clear_free * clear_free
                blocks_grown &= near > max(clear_grown, 0.0) ** 2
            free[window] &= ~blocks_free
            grown[window] &= ~blocks_grown
            # Blocked centres of ``grown`` lie within reach + 0.71 of the core.
            to_core = np.sqrt(np.square(dx)[None, :] + np.square(dy)[:, None])
            np.minimum(field[window], np.maximum(to_core - (reach + 0.75), 0.0), out=field[window])
        x, y = int(position[0]), int(position[1])
        grown[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2] = self.static[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        self.last = (grown, field)
        return free, grown


@dataclasses.dataclass
class SimResult:
    """A finished run: ``trajectory`` (T, 3) rows (t, x, y); ``plans``: (t, path) for each plan
    taken; ``replan_ms``: the latency of each re-plan; ``events``: (t, text); ``contacts``: the exact
    check's findings; ``lower_bound_time``: the static optimum / top speed (s)."""

    scenario: Scenario
    replanner: str
    seed: int
    reached: bool
    trajectory: np.ndarray
    plans: list
    replan_ms: list
    replans_found: int
    first_plan_ms: float
    events: list
    contacts: list
    lower_bound_time: float

    def metrics(self) -> dict:
        """The metrics file's content (SPEC), with ``replanner`` and ``first_plan_ms`` beside."""
        steps = np.diff(self.trajectory[:, 1:], axis=0)
        latency = np.asarray(self.replan_ms, dtype=np.float64)

        def rounded(value):
            return None if value is None or not math.isfinite(value) else round(float(value), 4)

        def stat(f):
            return rounded(f(latency)) if len(latency) else None

        return {
            "scenario": self.scenario.name, "seed": self.seed, "reached": self.reached,
            "collisions": len(self.contacts),
            "time_to_goal": rounded(self.trajectory[-1, 0]) if self.reached else None,
            "distance": rounded(float(np.hypot(*steps.T).sum()) if len(steps) else 0.0),
            "lower_bound_time": rounded(self.lower_bound_time), "replans": len(self.replan_ms),
            "replan_ms": {"median": stat(np.median), "p95": stat(lambda v: np.percentile(v, 95)), "max": stat(np.max)},
            "replanner": self.replanner, "replans_found": self.replans_found,
            "first_plan_ms": rounded(self.first_plan_ms),
            "trajectory": [[round(float(t), 4), round(float(x), 4), round(float(y), 4)] for t, x, y in self.trajectory],
        }


def shifted(scenario: Scenario, seed: int) -> Scenario:
    """The scenario for run ``seed``: as written for its own seed, otherwise every obstacle's phase
    moved by a random share of its period (drawn from ``seed``), so each seed meets another traffic."""
    if seed == scenario.seed:
        return scenario
    rng = np.random.default_rng(seed)
    obstacles = []
    for ob in scenario.obstacles:
        offset = rng.uniform(0.0, ob.period / ob.speed) if ob.speed > 0 and ob.period > 0 else 0.0
        obstacles.append(Obstacle(shape=ob.shape, path=ob.path, speed=ob.speed, mode=ob.mode, phase=ob.phase + offset,
                                  radius=ob.radius, size=ob.size))
    return dataclasses.replace(scenario, obstacles=tuple(obstacles), seed=seed)


def detours(plan: np.ndarray, zone: Sensed, radius: float, most: int = DETOURS) -> list:
    """Ways around the obstacle zones that ``plan`` crosses (nearest first, at most ``most``): for
    each, the plan with four waypoints added where it crosses, two on either side of the zone, so
    that MNHS on the individual's graph can take whichever side is free."""
    out = []
    a, d = plan[:-1], np.diff(plan, axis=0)
    length2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    for k in np.argsort(np.hypot(*(zone.centre - plan[0]).T)):
        if len(out) == most:
            break
        reach = zone.rho[k] + radius + float(np.hypot(*zone.half[k])) + 2.0
        t = np.clip(np.einsum("ij,ij->i", zone.centre[k] - a, d) / length2, 0.0, 1.0)
        nearest = a + t[:, None] * d
        gap = np.hypot(*(nearest - zone.centre[k]).T)
        i = int(np.argmin(gap))
        if gap[i] >= reach:
            continue
        along_piece = d[i] / math.sqrt(length2[i])
        normal = np.array([-along_piece[1], along_piece[0]])
        sides = [zone.centre[k] + side * reach * normal + step * reach * along_piece
                 for side in (1.0, -1.0) for step in (-1.0, 1.0)]
        out.append(np.vstack([plan[:i + 1], sides, plan[i + 1:]]))
    return out


class _Replanner:
    """How the robot gets a new plan: ``first()`` before t = 0, then ``again(...)`` (see the module)."""

    def __init__(self, kind: str, grid_map, scenario: Scenario, config: PlannerConfig, seed: int, sight=None):
        from mnhs_taichi.planner import Planner

        self.kind, self.map, self.scenario, self.config, self.seed = kind, grid_map, scenario, config, seed
        self.count = self.failures = 0
        self.make, self.sight = Planner, sight
        self.planner = Planner(grid_map, scenario.start, scenario.goal, config, rng=seed, sight=sight)

    def first(self, should_stop=None) -> np.ndarray | None:
        if self.kind == "grid":
            return self._grid(self.map.free, self.planner.free, self.planner.source)
        result = self.planner.run(should_stop)
        return result.path if result.feasible else None

    def again(self, position, free, grown, plan, zone: Sensed, lost: bool = False) -> np.ndarray | None:
        """A new plan from ``position`` (None: none found); ``plan``: the route being driven (or the one
        the robot stepped off), ``lost``: the robot has no plan to drive."""
        self.count += 1
        if self.kind == "grid":
            return self._grid(free, grown, position)
        if self.kind == "scratch":
            planner = self.make(self.map, self.scenario.start, self.scenario.goal, self.config, rng=self.seed + self.count,
                                sight=self.sight)
            planner.update_map(free, grown=grown, start=position)
            result = planner.run()
        else:
            planner = self.planner
            # After RESEED_AFTER re-plans in a row without a path (four times as many while the robot
            # still has a plan to drive), this one may search for a seed path on the grid when the
            # EA has none: slower, but it finds a way the population has lost.
            reseed = self.failures >= (RESEED_AFTER if lost else 4 * RESEED_AFTER)
            planner.update_map(free, grown=grown, reseed=reseed, start=position)
            if not planner.reachable:
                self.failures += 1
                return None   # the zones close every way: nothing to evolve until they move
            if plan is not None:
                planner.suggest(plan, *detours(plan, zone, self.config.radius))
            planner.extend(WARM_GENERATIONS)
            while not planner.done:
                planner.step()
            result = planner.result(refine=False)
            self.failures = 0 if result.feasible or reseed else self.failures + 1
        return result.path if result.feasible else None

    def _grid(self, free, grown, position) -> np.ndarray | None:
        from mnhs_taichi.grid import cell_centre
        from mnhs_taichi.mnhs import mnhs_grid

        cell = (int(position[0]), int(position[1]))
        if not (grown[cell[1], cell[0]] and grown[self.scenario.goal[1], self.scenario.goal[0]]):
            return None
        found = mnhs_grid(grown, cell, self.scenario.goal, alpha=1, connectivity=8)
        if not found.found:
            return None
        path = np.vstack([position, cell_centre(found.path)[1:]]) if len(found.path) > 1 else np.vstack(
            [position, cell_centre(found.path)])
        # The planners of the EA check their paths exactly; the grid search's is checked here.
        return path if validate_path(grown, path) and keeps_clearance(free, path, self.config.radius) else None


def simulate(scenario: Scenario, grid_map, config: PlannerConfig | None = None, replanner: str = "warm",
             seed: int | None = None, observer=None, should_stop=None, lower_bound: float | None = None) -> SimResult:
    """Run ``scenario`` on ``grid_map`` (its map, loaded); ``config``: the planner's (None:
    ``SIM_CONFIG``), its radius set to the robot's; ``replanner``: one of ``REPLANNERS``; ``seed``:
    the run's seed (None: the scenario's; another one also shifts the traffic, :func:`shifted`).
    ``lower_bound``: the exact static optimum px, when the caller has it (else it is computed).

    ``observer`` gets ``on_sim_start(scenario, grid_map)``, ``on_tick(t, position, sensed, plan)``,
    ``on_replan(t, milliseconds)`` and ``on_event(t, text)`` where it has them; ``should_stop`` is
    polled every tick (the run then ends where it is, not reached)."""
    if replanner not in REPLANNERS:
        raise ValueError(f"replanner must be one of {', '.join(REPLANNERS)}, got {replanner!r}")
    seed = scenario.seed if seed is None else int(seed)
    scenario = shifted(scenario, seed)
    robot = scenario.robot
    config = dataclasses.replace(config or SIM_CONFIG, radius=robot.radius, planner="ea")
    if lower_bound is None:
        from mnhs_taichi import plan as plan_once

        lower_bound = plan_once(grid_map, scenario.start, scenario.goal,
                                dataclasses.replace(config, planner="exact")).length
    events: list = []

    def event(t: float, text: str) -> None:
        events.append((t, text))
        notify(observer, "on_event", t, text)

    notify(observer, "on_sim_start", scenario, grid_map)
    t0 = time.perf_counter()
    occupancy = Occupancy(grid_map.free, robot.radius, keep_clear=robot.radius + robot.speed * REPLAN_EVERY)
    planning = _Replanner(replanner, grid_map, scenario, config, seed, sight=occupancy.sight)
    plan = planning.first(should_stop)
    first_ms = (time.perf_counter() - t0) * 1e3
    event(0.0, f"first plan ({replanner}): " + (f"{path_length(plan):.1f} px" if plan is not None else "no path")
          + f" in {first_ms:.0f} ms")
    goal = np.asarray(scenario.goal, dtype=np.float64) + 0.5
    position = np.asarray(scenario.start, dtype=np.float64) + 0.5
    plans = [(0.0, plan)] if plan is not None else []
    replan_ms: list[float] = []
    replans_found = 0
    last_plan, t, reached, stale, last_kind, hint = 0.0, 0.0, False, plan is None, "drive", plan
    trajectory = [(0.0, *position)]
    sensed_next = sense(scenario.obstacles, 0.0)
    notify(observer, "on_tick", 0.0, position, sensed_next, plan)
    for tick in range(math.floor(scenario.time_limit / scenario.dt + 1e-9)):
        if should_stop is not None and should_stop():
            event(t, "interrupted")
            break
        sensed = sensed_next
        zone = zones(sensed, REPLAN_EVERY)
        blocked = plan is not None and math.isfinite(first_contact_with(
            zone, _pieces(plan, robot.speed, HORIZON), robot.radius, still=True))
        if stale or t - last_plan >= REPLAN_EVERY - 1e-9 or (blocked and t - last_plan >= MIN_GAP - 1e-9):
            started = time.perf_counter()
            free, grown = occupancy.at(zone, position)
            found = planning.again(position, free, grown, hint, zone, lost=stale)
            replans_found += found is not None
            why = "off the plan" if stale else "blocked ahead" if blocked else "steady"
            replan_ms.append((time.perf_counter() - started) * 1e3)
            notify(observer, "on_replan", t, replan_ms[-1])
            if found is None and stale and hint is not None and len(hint) > 1:
                back = np.vstack([position, hint[1:]])   # the old route, if the robot can rejoin it
                if keeps_clearance(grid_map.free, back[:2], robot.radius):
                    found, why = back, why + ", back to the old route"
            if found is not None:
                plan, stale = found, False
                plans.append((t, plan))
            elif stale:
                plan = None
            event(t, f"re-plan ({why}, {replan_ms[-1]:.0f} ms): " + (
                f"{path_length(found):.1f} px" if found is not None else "no path" + ("" if plan is None else ", keeping the plan")))
            last_plan = t
        move = choose_move(position, plan, sensed, grid_map.free, robot, scenario.dt)
        if move.kind != last_kind:
            event(t, move.kind + ("" if move.safe else " (no safe move: the latest contact)"))
            last_kind = move.kind
        if move.plan is None and plan is not None and len(plan) > 1:
            hint = np.vstack([move.point, plan[1:]])   # the old route, from where the robot stepped to
        plan, stale = move.plan, stale or move.plan is None
        hint = plan if plan is not None else hint
        position, t = move.point, (tick + 1) * scenario.dt
        trajectory.append((t, *position))
        sensed_next = sense(scenario.obstacles, t)
        notify(observer, "on_tick", t, position, sensed_next, plan)
        if math.dist(position, goal) < 1e-9:
            reached = True
            event(t, "goal reached")
            break
    trajectory = np.asarray(trajectory, dtype=np.float64)
    found_contacts = contacts(trajectory, robot.radius, scenario.obstacles, grid_map.free)
    for contact in found_contacts:
        event(contact.time, f"collision with {contact.what}")
    return SimResult(scenario, replanner, seed, reached, trajectory, plans, replan_ms, replans_found, first_ms,
                     events, found_contacts, lower_bound / robot.speed)
