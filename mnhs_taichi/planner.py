"""The fused planner (sections IV-V) as a stepping engine: the EA places waypoints, the kernel builds
every graph, MNHS scores them, one generation per :meth:`Planner.step`.

The caller owns the loop (as with pymoo's ``next()`` or Optuna's ask/tell): it steps, may re-aim the
planner between steps (:meth:`Planner.update_map`, :meth:`Planner.move_start`) and asks for the
:meth:`Planner.result` whenever it likes. Beyond the paper, each switchable in
:class:`~mnhs_taichi.config.PlannerConfig`: part of the first population is seeded from a coarse-grid
path (``seeding.py``); a route that needs more than ``beta`` waypoints is evolved leg by leg
(``legs.py``), or with ``legs=False`` ``beta`` grows to fit it; the reported path is pulled taut
(``refine.py``) and has always passed the float64 reference. The engine never imports Rerun:
observers get events.
"""

import math
import time

import numpy as np

from mnhs_taichi import ea, legs, seeding
from mnhs_taichi.config import PlannerConfig, make_rng
from mnhs_taichi.errors import EndpointError
from mnhs_taichi.events import GenerationRecord, PlanResult, PlanStatus, Problem, Snapshot, notify
from mnhs_taichi.final import PathPool, final_path
from mnhs_taichi.fitness import Scorer, edge_weights, graph_points, ranking
from mnhs_taichi.geometry import keeps_clearance, path_length, validate_path
from mnhs_taichi.grid import NOT_CONNECTED, as_grid_map, cell_centre, connected, inflate, problem_grid
from mnhs_taichi.mnhs import SearchInterrupted

STAGES = ("prepare", "seed", "kernel", "mnhs", "ea", "refine", "validate")


class Planner:
    """One run of the fused planner on map ``m`` (a GridMap or (H, W) bool array) from cell ``start``
    to cell ``goal`` ((x, y) ints; None = SPEC's defaults).

    ``rng``: an int seed or a ``numpy.random.Generator``. ``sight``: None for the Taichi kernels, or
    any object with ``pairs(points)`` / ``segments(a, b)`` (``sight.py``), or a factory
    ``free -> backend``; a backend object's class is called with the new grid on :meth:`update_map`.
    ``observer``: see ``events.Observer``.

    Construction only checks the problem (raising ``EndpointError`` or ``ValueError``) and whether
    start and goal are connected at all (``reachable``; if not, the run ends at once with no path);
    the line of sight, the seed path and the first population are made at the first :meth:`step`, so
    a caller can check the input before Taichi starts, and need not start it for an unreachable goal.
    """

    def __init__(self, m, start=None, goal=None, config: PlannerConfig = PlannerConfig(), rng=0,
                 sight=None, observer=None):
        if not isinstance(config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {type(config).__name__}")
        self.map = as_grid_map(m)
        self.config = config
        self.rng, self.seed = make_rng(rng)
        self.observer = observer
        self._sight = sight if hasattr(sight, "pairs") else None
        self._sight_factory = type(sight) if self._sight is not None else sight
        self.base_free = self.map.free
        self.free, self.start, self.goal = problem_grid(self.base_free, config.radius, start, goal)
        self.source, self.target = cell_centre(self.start), cell_centre(self.goal)
        t0 = time.perf_counter()
        self.reachable = connected(self.free, self.start, self.goal)
        self.generation = 0
        self.generations = config.generations
        self.history: list[GenerationRecord] = []
        self.timings = dict.fromkeys(STAGES, 0.0)
        self.timings["prepare"] = time.perf_counter() - t0   # the connectivity check
        self.notes: list[str] = []
        self.status: PlanStatus | None = None
        self.beta = config.beta
        self.should_stop = None
        self._started = False
        self._fallback: np.ndarray | None = None
        self._fallback_stale = True
        self._pool = PathPool()
        self._result: PlanResult | None = None
        self._scorer = Scorer(config.alpha, config.stop)
        self._legs: legs.Legs | None = None   # a long route's leg-wise EA (legs.py), else one graph each
        self._restart_legs = False

    @property
    def done(self) -> bool:
        """True after the last generation, an interrupt, or a problem without any path."""
        return self.status is not None or self.generation >= self.generations

    def step(self) -> Snapshot | None:
        """Run one generation and return its snapshot (None when the setup itself ended the run)."""
        if self.done:
            raise RuntimeError("the planner is done: read result(), or extend() it")
        self._setup()
        if self.status is not None:
            return None
        if self._restart_legs:
            self._restart_legs = False
            if self._seed_path() is None:
                self.status = PlanStatus.NO_PATH   # step() returned above unless the status was None
                self.notes.append("no seed path on the new grid for the long route")
                return None
            self._start_legs(len(self._fallback) - 2, self.generations - self.generation)
        if self._legs is not None:
            return self._leg_step()
        config = self.config
        t0 = time.perf_counter()
        points = graph_points(self.population, self.frame, self.source, self.target)
        visibility = self.sight.pairs(points)
        t1 = time.perf_counter()
        weights = edge_weights(visibility, points, config.monotone)
        lengths, paths, gaps = self._scorer.population(weights, points)
        order = ranking(lengths, gaps)
        self._pool.add(lambda p: self._exact_path(points[p], paths[p]), lengths, order)
        t2 = time.perf_counter()
        generation = self.generation
        if generation < self.generations - 1:
            sigma = ea.mutation_sigma(self.frame, config.mutation, generation + 1, self.generations)
            self.population = ea.next_generation(self.population, order, self.breeding, sigma, self.frame,
                                                 self.rng)
        t3 = time.perf_counter()
        feasible = np.isfinite(lengths)
        best = order[0]
        record = GenerationRecord(
            generation, float(lengths[best]) if feasible[best] else math.nan,
            float(lengths[feasible].mean()) if feasible.any() else math.nan, float(feasible.mean()),
            t1 - t0, t2 - t1, t3 - t2)
        self.history.append(record)
        for stage, seconds in (("kernel", t1 - t0), ("mnhs", t2 - t1), ("ea", t3 - t2)):
            self.timings[stage] += seconds
        self.generation += 1
        self._result = None
        best_path = self._exact_path(points[best], paths[best]) if feasible[best] else None
        snap = Snapshot.of(record, points, weights[best], best_path, best)
        notify(self.observer, "on_generation", snap)
        return snap

    def _leg_step(self) -> Snapshot:
        found = self._legs.step(self.sight, self.config.alpha, self.config.stop, time.perf_counter)
        lengths = found.lengths
        feasible = np.isfinite(lengths)
        seconds = found.seconds
        best = found.best_length if math.isfinite(found.best_length) else math.nan   # a leg without a path
        record = GenerationRecord(
            self.generation, best, float(lengths[feasible].mean()) if feasible.any() else math.nan,
            float(feasible.mean()), *seconds)
        self.history.append(record)
        for stage, spent in zip(("kernel", "mnhs", "ea"), seconds):
            self.timings[stage] += spent
        self._pool.add(lambda _: found.best_path, np.array([found.best_length]), np.array([0]))
        self.generation += 1
        self._result = None
        snap = Snapshot(generation=record.generation, waypoints=found.points[:, 1:-1],
                        best_waypoints=found.points[0, 1:-1], best_edges=found.best_edges,
                        best_path=found.best_path, record=record)
        notify(self.observer, "on_generation", snap)
        return snap

    def run(self, should_stop=None) -> PlanResult:
        """Step to the end; ``should_stop()`` is polled between generations and inside the long
        stages, and True ends the run there with status INTERRUPTED."""
        self.should_stop = should_stop
        try:
            while not self.done:
                self.step()
                if should_stop is not None and not self.done and should_stop():
                    self.status = PlanStatus.INTERRUPTED
        finally:
            self.should_stop = None
        return self.result()

    def extend(self, generations: int) -> None:
        """Allow ``generations`` more steps (a warm re-plan after :meth:`update_map`)."""
        self.generations = max(self.generations, self.generation) + int(generations)
        if self.status is PlanStatus.INTERRUPTED:
            self.status = None

    def update_map(self, free: np.ndarray, *, grown: np.ndarray | None = None, reseed: bool = True,
                   start=None) -> None:
        """A new occupancy grid (H, W) bool, the map's shape, obstacles not yet grown by the radius.
        The population is kept and re-scored at the next step; paths found on the old grid are
        forgotten, so no later step or result reports one the new grid blocks.

        ``grown``: the same grid already grown by the radius, where the caller has it cheaper (a
        simulator grows only what moved); every reported path is still checked exactly against
        ``free``. ``reseed=False``: no seed path is searched for on the new grid, so a result with no
        EA path holding is "no path" at once (a warm re-plan that must stay fast). ``start``: move the
        start there too (:meth:`move_start`), with one connectivity check for both."""
        free = np.array(free, dtype=bool)   # a copy: the caller may go on changing theirs
        if free.shape != self.base_free.shape:
            raise ValueError(f"the new grid must have the map's shape {self.base_free.shape}, got {free.shape}")
        if grown is not None and np.shape(grown) != free.shape:
            raise ValueError(f"the grown grid must have the map's shape {free.shape}, got {np.shape(grown)}")
        if start is not None:
            self._move_start(start)
        self.base_free = free
        self.free = inflate(free, self.config.radius) if grown is None else np.array(grown, dtype=bool)
        if self._started and self.status is not PlanStatus.NO_PATH:
            self.sight = self._make_sight(self.free)
        self._forget(reseed)

    def move_start(self, point, *, reseed: bool = True) -> None:
        """The start moves to ``point`` (x, y) px, a float point (the robot's position). The waypoints
        keep their places on the map; the source-goal frame turns to the new source. ``reseed`` as
        for :meth:`update_map`."""
        self._move_start(point)
        self._forget(reseed)

    def _move_start(self, point) -> None:
        point = np.asarray(point, dtype=np.float64).reshape(2)
        height, width = self.free.shape
        if not (np.isfinite(point).all() and 0 < point[0] < width and 0 < point[1] < height):
            raise EndpointError(f"start {tuple(point)} is off the map ({width}x{height} px)")
        self.source = point
        self.start = (int(point[0]), int(point[1]))
        if self._started:
            on_map = self.frame.to_map(self.population)
            self.frame = ea.Frame.between(self.source, self.target, (self.map.width, self.map.height))
            self.population = ea.repair(self.frame, self.frame.to_frame(on_map))

    def suggest(self, *polylines) -> None:
        """Put polylines (K, 2) px from the start to the goal into the population in place of its last
        individuals (never an elite), one each: its turning points, the rest of the waypoints spread
        along it. They need not be free: they are scored like any individual. A re-planning caller
        hands in the plan it is driving (and detours of it), so the EA keeps that route while it
        looks for a better one."""
        polylines = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines]
        if any(len(p) < 2 for p in polylines):
            raise ValueError("a suggested path needs at least its two ends")
        self._setup()
        if self._legs is not None:
            raise RuntimeError("suggest() needs one graph per individual; this route is evolved leg by leg "
                               "(PlannerConfig(legs=False) turns that off)")
        room = self.config.population - self.config.elite
        if self.status is not None or not polylines or room <= 0:
            return
        for k, polyline in enumerate(polylines[:room]):
            self.population[-1 - k] = seeding.seeded_individuals(self.frame, polyline, 1, self.beta, self.rng)[0]

    def _forget(self, reseed: bool = True) -> None:
        was = self.reachable
        self.reachable = connected(self.free, self.start, self.goal)
        if self._started and not was and self.reachable and self.status is PlanStatus.NO_PATH:
            # The grid or the start changed and the goal can be reached again: the run goes on.
            self.status = None
            self.sight = self._make_sight(self.free)
            self.notes = [note for note in self.notes if note != NOT_CONNECTED]
        self._pool.clear()
        self._scorer.forget()
        self._fallback, self._fallback_stale = None, reseed
        if self._legs is not None:
            # A long route starts again from a seed path on the new grid or start, at the next step.
            self._legs, self._fallback_stale = None, True
            self._restart_legs = True
        self._result = None

    def result(self, refine: bool | None = None) -> PlanResult:
        """The best path so far that passes the float64 check, refined when ``refine`` says so (None:
        as the config says; a warm re-plan that hands its plan back with :meth:`suggest` may skip it)."""
        self._setup()
        if self._result is not None and refine is None:
            return self._result
        t_begin = time.perf_counter()
        timings = dict(self.timings)
        fallbacks = [self._fallback] if not self._fallback_stale and self._fallback is not None else []
        if self._legs is not None and self._pool.kept:
            fallbacks = []   # the leg-wise EA's best route is never longer than the seed path
        # An interrupted run reports what it has at once, unrefined.
        tighten = (self.config.refine if refine is None else refine) and self.status is not PlanStatus.INTERRUPTED
        notify(self.observer, "on_stage", "refine", True)
        path, ea_length = final_path(self.sight, self._pool.candidates(), fallbacks, tighten, timings,
                                     self._accept) if self.sight is not None else (None, math.nan)
        if path is None and self._legs is not None and self._fallback is not None and not self._fallback_stale:
            path, _ = final_path(self.sight, [], [self._fallback], tighten, timings, self._accept)
        if path is None and self._fallback_stale and self.status is None:
            # The grid changed or the start moved since the seed path was made, and no EA path holds.
            fallback = self._seed_path()
            if fallback is not None:
                path, _ = final_path(self.sight, [], [fallback], tighten, timings, self._accept)
        notify(self.observer, "on_stage", "refine", False)
        found = path is not None
        status = self.status if self.status is not None else PlanStatus.NO_PATH
        if status is not PlanStatus.INTERRUPTED:
            status = PlanStatus.FOUND if found else PlanStatus.NO_PATH
        notes = list(self.notes)
        if found and self._pool.kept and math.isnan(ea_length):
            notes.append("no EA path passed the float64 check: the seed path, refined, is reported")
        timings["total"] = sum(self.timings.values()) + time.perf_counter() - t_begin
        result = PlanResult(
            path=path if found else np.zeros((0, 2)), length=path_length(path) if found else math.inf,
            feasible=found, status=status, history=list(self.history), start=self.start, goal=self.goal,
            beta=self.beta, timings=timings, seed=self.seed, config=self.config, ea_length=ea_length,
            notes=notes, legs=0 if self._legs is None else self._legs.size)
        if refine is None:
            self._result = result
        notify(self.observer, "on_finish", result)
        return result

    def _make_sight(self, free: np.ndarray):
        if self._sight is not None and np.array_equal(self._sight.free, free):
            return self._sight
        if self._sight_factory is None:
            from mnhs_taichi.visibility import TaichiSight as factory
        else:
            factory = self._sight_factory
        return factory(free)

    def _interrupted(self) -> bool:
        return self.should_stop is not None and bool(self.should_stop())

    def _setup(self) -> None:
        if self._started:
            return
        self._started = True
        config = self.config
        t0 = time.perf_counter()
        self.frame = ea.Frame.between(self.source, self.target, (self.map.width, self.map.height))
        self.breeding = ea.Breeding(size=config.population, elite=config.elite, crossover=config.crossover)
        # An unreachable goal is answered before the line of sight is even built.
        self.sight = self._make_sight(self.free) if self.reachable else None
        self.timings["prepare"] += time.perf_counter() - t0
        if not self.reachable:
            self.status = PlanStatus.NO_PATH
            self.notes.append(NOT_CONNECTED)
        elif config.seed_fraction > 0 and self._seed_path() is not None:
            turns = len(self._fallback) - 2
            if legs.needs_legs(config, turns):
                self.generations = legs.leg_generations(config)
                self._start_legs(turns, self.generations)
            else:
                self.beta, note = seeding.grown_beta(config, turns)
                self.notes.extend([note] if note else [])
        seed = self._fallback if self.status is None else None
        self.population = seeding.first_population(self.frame, config, self.beta, seed, self.rng)
        notify(self.observer, "on_start", Problem(
            self.free, self.base_free, self.start, self.goal, self.source, self.target, config, self.seed,
            self.beta, self.map.name, self.map.unknown, self.map.resolution, self.map.origin))

    def _start_legs(self, turns: int, generations: int) -> None:
        """Evolve the seed path's route leg by leg (``legs.py``) for ``generations``, with ``beta``
        grown to fit it."""
        self.beta = max(self.config.beta, int(math.ceil(seeding.GROWTH * turns)))
        self._legs = legs.Legs(self._fallback, self.beta, self.free, self.config,
                               self.rng, generations)
        self.notes.append(f"the route needs {turns} waypoints: beta = {self.beta}, evolved in legs of "
                          f"{legs.LEG} waypoints by {self._legs.size} individuals for {generations} generations")

    def _accept(self, path: np.ndarray) -> bool:
        """The float64 check of a path to report: line of sight on the grown grid and, with a robot
        radius, that clearance from every obstacle square of the map."""
        return validate_path(self.free, path) and keeps_clearance(self.base_free, path, self.config.radius)

    def _exact_path(self, points: np.ndarray, ids: np.ndarray) -> np.ndarray:
        path = points[ids].astype(np.float64)
        path[0], path[-1] = self.source, self.target   # exact, not their float32 copies
        return path

    def _seed_path(self) -> np.ndarray | None:
        """The coarse-grid seed path on the current grid (made once per grid and start)."""
        if not self._fallback_stale or self.config.seed_fraction == 0 or self.status is PlanStatus.NO_PATH:
            return self._fallback
        self._fallback_stale = False
        notify(self.observer, "on_stage", "seed", True)
        t0 = time.perf_counter()
        try:
            seeded = seeding.seed_path(self.sight, self.source, self.target, interrupt=self._interrupted)
        except SearchInterrupted:
            self.status, seeded = PlanStatus.INTERRUPTED, None
        self.timings["seed"] += time.perf_counter() - t0
        notify(self.observer, "on_stage", "seed", False)
        self._fallback = None if seeded is None else seeded.points
        return self._fallback
