"""The fused planner (sections IV-V) as a stepping engine, one generation per :meth:`Planner.step`; the
caller owns the loop (pymoo's ``next()``, Optuna's ask/tell), may re-aim the planner between steps
(:meth:`Planner.update_map`, :meth:`Planner.move_start`) and reads :meth:`Planner.result`.

Beyond the paper (each switchable in :class:`~mnhs_taichi.config.PlannerConfig`): a coarse-grid seed path
(``seeding.py``); a route longer than ``beta`` evolved leg by leg, or ``beta`` grown to fit it
(``seeding.waypoints``, the one beta rule; the strategies of ``strategies.py``); an early stop when the
best path stalls; the reported path pulled taut (``refine.py``), always passed by the float64 check."""

import math
import time
from functools import partial

import numpy as np

from mnhs_taichi.config import PlannerConfig, make_rng
from mnhs_taichi.engine import ea, legs, seeding
from mnhs_taichi.engine.final import PathPool, final_path
from mnhs_taichi.engine.strategies import LegWise, OneGraph
from mnhs_taichi.events import GenerationRecord, PlanResult, PlanStatus, RunStart, notify
from mnhs_taichi.geometry import path_length
from mnhs_taichi.maps.grid import NOT_CONNECTED
from mnhs_taichi.problem import Problem
from mnhs_taichi.polish import exact_band
from mnhs_taichi.search.mnhs import SearchInterrupted
from mnhs_taichi.sight import sight_factory

STAGES = ("prepare", "seed", "kernel", "mnhs", "ea", "refine", "validate")


class Planner:
    """One run of the fused planner on map ``m`` (a GridMap, an (H, W) bool array or a
    :class:`~mnhs_taichi.problem.Problem`) from cell ``start`` to cell ``goal`` ((x, y) ints; None = SPEC's
    defaults; a Problem brings its own).

    ``rng``: an int seed or a ``numpy.random.Generator``. ``sight``: the line-of-sight seam
    (``sight.sight_factory``): None for the Taichi kernels, a backend object with ``pairs`` / ``segments``
    (kept while the grid is its own, else asked for ``for_problem``), or a factory ``problem -> backend``.
    ``observer``: see ``events.Observer``. ``polish``: refinement's last step (None: none).

    Construction only checks the problem (``EndpointError``, ``ValueError``) and whether start and goal are
    connected (``reachable``; if not, the run ends at once with no path); the line of sight, the seed path
    and the first population are made at the first :meth:`step`, so Taichi starts only then."""

    def __init__(self, m, start=None, goal=None, config: PlannerConfig = PlannerConfig(), rng=0,
                 sight=None, observer=None, polish=exact_band):
        if not isinstance(config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {type(config).__name__}")
        self.problem = m if isinstance(m, Problem) else Problem.build(m, config.radius, start, goal)
        if self.problem.radius != config.radius:
            raise ValueError(f"the problem is for radius {self.problem.radius:g}, the config says {config.radius:g}")
        self.map, self.config = self.problem.map, config
        self.rng, self.seed = make_rng(rng)
        self.observer, self.polish = observer, polish
        self._make_sight = sight_factory(sight)
        t0 = time.perf_counter()
        self.reachable = self.problem.reachable
        self.generation, self.generations = 0, config.generations
        self._counted = 0   # history before the last extend(): the stall rule counts what came after
        self.history: list[GenerationRecord] = []
        self.timings = dict.fromkeys(STAGES, 0.0)
        self.timings["prepare"] = time.perf_counter() - t0   # the connectivity check
        self.notes: list[str] = []
        self.status: PlanStatus | None = None
        self.beta, self.should_stop, self.sight = config.beta, None, None
        self.strategy: OneGraph | LegWise | None = None
        self._started, self._fallback, self._fallback_stale = False, None, True
        self._restart = False   # a leg-wise route starts again from a seed path at the next step
        self._pool, self._result = PathPool(), None   # the result: kept until something changes

    free = property(lambda self: self.problem.grown, doc="(H, W) bool: the grid planned on (grown by the radius)")
    base_free = property(lambda self: self.problem.free, doc="(H, W) bool: the grid before growing")
    start = property(lambda self: self.problem.start)
    goal = property(lambda self: self.problem.goal)
    source = property(lambda self: self.problem.source, doc="(2,) px: the point planned from")
    target = property(lambda self: self.problem.target, doc="(2,) px: the point planned to")

    @property
    def done(self) -> bool:
        """True after the last generation (``config.stall`` may make one the last), an interrupt, or a
        problem without any path."""
        return self.status is not None or self.generation >= self.generations

    def step(self):
        """Run one generation and return its :class:`~mnhs_taichi.events.Snapshot` (None when the
        setup itself ended the run)."""
        if self.done:
            raise RuntimeError("the planner is done: read result(), or extend() it")
        self._setup()
        if self.status is not None:
            return None
        if self._restart:
            if self._seed_path() is None:
                self.status = PlanStatus.NO_PATH
                self.notes.append("no seed path on the new grid for the long route")
                return None
            self._restart = False
            self._start_legs(len(self._fallback) - 2, self.generations - self.generation)
        found = self.strategy.step(self.sight, self.source, self.target, self.generation, self.generations,
                                   self._pool)
        lengths, feasible = found.lengths, np.isfinite(found.lengths)
        record = GenerationRecord(self.generation, found.best,
                                  float(lengths[feasible].mean()) if feasible.any() else math.nan,
                                  float(feasible.mean()), *found.seconds)
        self.history.append(record)
        stall = self.strategy.stalled(self.history[self._counted:])
        if stall:   # the best path has stalled: this generation is the last
            self.generations, self.notes = self.generation + 1, [*self.notes, stall]
        for stage, seconds in zip(("kernel", "mnhs", "ea"), found.seconds):
            self.timings[stage] += seconds
        self.generation += 1
        self._result = None
        snap = found.snapshot(record)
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
        self._counted = len(self.history)
        if self.status is PlanStatus.INTERRUPTED:
            self.status = None

    def update_map(self, free: np.ndarray, *, grown: np.ndarray | None = None, clearance: np.ndarray | None = None,
                   reseed: bool = True, start=None) -> None:
        """A new occupancy grid (H, W) bool, the map's shape, obstacles not yet grown by the radius. The
        population is kept and re-scored at the next step; paths found on the old grid are forgotten, so no
        later step or result reports one the new grid blocks.

        ``grown``: the same grid already grown by the radius, and ``clearance`` a lower bound of its clearance
        field, where the caller has them cheaper (a simulator draws in only what moved); every reported path
        is still checked exactly against ``free``. ``reseed=False``: no seed path is searched for on the new
        grid, so a result with no EA path holding is "no path" at once (a warm re-plan that must stay fast).
        ``start``: move the start there too (:meth:`move_start`), with one connectivity check for both."""
        problem = self.problem.regridded(free, grown, clearance)
        if start is not None:
            self._move_start(start, problem)
        else:
            self.problem = problem
        if self._started and self.status is not PlanStatus.NO_PATH:
            self.sight = self._make_sight(self.problem)
        self._forget(reseed)

    def move_start(self, point, *, reseed: bool = True) -> None:
        """The start moves to ``point`` (x, y) px, a float point (the robot's position). The waypoints keep
        their places on the map; the source-goal frame turns to the new source. ``reseed`` as for
        :meth:`update_map`."""
        self._move_start(point, self.problem)
        self._forget(reseed)

    def _move_start(self, point, problem: Problem) -> None:
        self.problem = problem.moved(point)
        if self._started:
            self._one_graph.move_source(self.source, self.target, (self.map.width, self.map.height))

    def suggest(self, *polylines) -> None:
        """Put polylines (K, 2) px from the start to the goal into the population in place of its last
        individuals (never an elite), one each: its turning points, the rest of the waypoints spread along it.
        They need not be free: they are scored like any individual. A re-planning caller hands in the plan it
        is driving (and detours of it), so the EA keeps that route while it looks for a better one."""
        polylines = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines]
        if any(len(p) < 2 for p in polylines):
            raise ValueError("a suggested path needs at least its two ends")
        self._setup()
        if not self.strategy.takes_suggestions:
            raise RuntimeError("suggest() needs one graph per individual; this route is evolved leg by leg "
                               "(PlannerConfig(legs=False) turns that off)")
        room = self.config.population - self.config.elite
        if self.status is not None or not polylines or room <= 0:
            return
        self.strategy.suggest(polylines, room)

    def _forget(self, reseed: bool = True) -> None:
        was = self.reachable
        self.reachable = self.problem.reachable
        if self._started and not was and self.reachable and self.status is PlanStatus.NO_PATH:
            # The grid or the start changed and the goal can be reached again: the run goes on.
            self.status = None
            self.sight = self._make_sight(self.problem)
            self.notes = [note for note in self.notes if note != NOT_CONNECTED]
        self._pool.clear()
        if self.strategy is not None:
            self._one_graph.forget()
        self._fallback, self._fallback_stale = None, reseed
        if isinstance(self.strategy, LegWise):
            # A long route starts again from a seed path on the new grid or start, at the next step.
            self._fallback_stale, self._restart = True, True
        self._result = None

    def result(self, refine: bool | None = None) -> PlanResult:
        """The best path so far that passes the float64 check, refined when ``refine`` says so (None: as the
        config says; a warm re-plan that hands its plan back with :meth:`suggest` may skip it)."""
        self._setup()
        if self._result is not None and refine is None:
            return self._result
        t_begin = time.perf_counter()
        timings = dict(self.timings)
        leg_wise = isinstance(self.strategy, LegWise) and not self._restart
        fallbacks = [self._fallback] if not self._fallback_stale and self._fallback is not None else []
        if leg_wise and self._pool.kept:
            fallbacks = []   # the leg-wise EA's best route is never longer than the seed path
        # An interrupted run reports what it has at once, unrefined.
        tighten = (self.config.refine if refine is None else refine) and self.status is not PlanStatus.INTERRUPTED
        accept = self.problem.accepts
        polish = partial(self.polish, self.problem, width=self.config.polish, should_stop=self.should_stop) if self.polish else None
        notify(self.observer, "on_stage", "refine", True)
        path, ea_length = final_path(self.sight, self._pool.candidates(), fallbacks, tighten, timings,
                                     accept, polish) if self.sight is not None else (None, math.nan)
        if path is None and leg_wise and self._fallback is not None and not self._fallback_stale:
            path, _ = final_path(self.sight, [], [self._fallback], tighten, timings, accept, polish)
        if path is None and self._fallback_stale and self.status is None:
            # The grid changed or the start moved since the seed path was made, and no EA path holds.
            fallback = self._seed_path()
            if fallback is not None:
                path, _ = final_path(self.sight, [], [fallback], tighten, timings, accept, polish)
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
            notes=notes, legs=self.strategy.individuals_per_leg if leg_wise else 0)
        if refine is None:
            self._result = result
        notify(self.observer, "on_finish", result)
        return result

    def _setup(self) -> None:
        if self._started:
            return
        self._started = True
        config = self.config
        t0 = time.perf_counter()
        frame = ea.Frame.between(self.source, self.target, (self.map.width, self.map.height))
        # An unreachable goal is answered before the line of sight is even built.
        self.sight = self._make_sight(self.problem) if self.reachable else None
        self.timings["prepare"] += time.perf_counter() - t0
        leg_wise = False
        if not self.reachable:
            self.status = PlanStatus.NO_PATH
            self.notes.append(NOT_CONNECTED)
        elif config.seed_fraction > 0 and self._seed_path() is not None:
            turns = len(self._fallback) - 2
            self.beta, leg_wise, note = seeding.waypoints(config, turns)
            if leg_wise:
                self.generations = legs.leg_generations(config)
                self._start_legs(turns, self.generations)
            self.notes.extend([note] if note else [])
        seed = self._fallback if self.status is None else None
        # The one-graph population is drawn in the leg-wise case too, where it is not evolved: the
        # random stream, and so every leg-wise result, stays that of the golden set.
        self._one_graph = OneGraph(config, frame, self.beta, seed, self.rng)
        if not leg_wise:
            self.strategy = self._one_graph
        individuals = self.strategy.individuals_per_leg or config.population
        notify(self.observer, "on_start", RunStart(self.problem, config, self.seed, self.beta, self.generations,
                                                   individuals))

    def _start_legs(self, turns: int, generations: int) -> None:
        """Evolve the seed path's route leg by leg (``legs.py``) for ``generations``."""
        self.beta = seeding.leg_beta(self.config, turns)
        self.strategy = LegWise(self._fallback, self.beta, self.free, self.config, self.rng, generations)
        self.notes.append(self.strategy.note(turns, generations))

    def _seed_path(self) -> np.ndarray | None:
        """The coarse-grid seed path on the current grid (made once per grid and start)."""
        if not self._fallback_stale or self.config.seed_fraction == 0 or self.status is PlanStatus.NO_PATH:
            return self._fallback
        self._fallback_stale = False
        notify(self.observer, "on_stage", "seed", True)
        t0 = time.perf_counter()
        try:
            seeded = seeding.seed_path(self.sight, self.source, self.target,
                                       interrupt=lambda: self.should_stop is not None and bool(self.should_stop()))
        except SearchInterrupted:
            self.status, seeded = PlanStatus.INTERRUPTED, None
        self.timings["seed"] += time.perf_counter() - t0
        notify(self.observer, "on_stage", "seed", False)
        self._fallback = None if seeded is None else seeded.points
        return self._fallback
