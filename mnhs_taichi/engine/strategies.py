"""The two ways the engine evolves a route, behind one small interface.

- :class:`OneGraph`: the paper's EA (section IV), one graph of ``beta`` waypoints per individual;
  it takes suggested routes into its population (a re-planning caller hands back the plan it drives).
- :class:`LegWise`: a route that needs more waypoints than ``beta`` evolved leg by leg
  (``legs.py``); it starts again from a seed path after the grid or the start changed.

Both answer :meth:`step` with a :class:`Outcome`: the generation's lengths, the best length, the
times of its stages and the snapshot the observers get. The :class:`~.planner.Planner` owns the
loop, the problem, the line of sight and the path pool; a strategy owns its population.
"""

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from mnhs_taichi.engine import ea, legs, seeding
from mnhs_taichi.engine.fitness import Scorer, edge_weights, graph_points, ranking
from mnhs_taichi.maps.grid import without_holes
from mnhs_taichi.maps.memo import per_grid
from mnhs_taichi.events import GenerationRecord, Snapshot


@dataclass(frozen=True)
class Outcome:
    """One generation as a strategy ran it: ``lengths`` (P,) px (inf = infeasible), ``best`` px (nan
    when none is feasible), ``seconds`` (line of sight, MNHS, breeding) and ``snapshot(record)``."""

    lengths: np.ndarray
    best: float
    seconds: tuple[float, float, float]
    snapshot: Callable[[GenerationRecord], Snapshot]


def stalled(history, window: int) -> bool:
    """Has the best length of ``history`` (GenerationRecords) not got shorter in its last ``window``
    generations (by more than 1e-9 of it)? Never while ``window`` is 0 or the best is none."""
    if window <= 0 or len(history) <= window or not math.isfinite(history[-1].best):
        return False
    return not history[-1].best < history[-1 - window].best * (1.0 - 1e-9)


class OneGraph:
    """The paper's EA on ``frame`` (the rotated source-goal frame) with ``beta`` waypoints per
    individual; the first population is seeded from ``seed_path`` (px, or None) by the config's
    ``seed_fraction``."""

    takes_suggestions = True
    individuals_per_leg = 0

    def __init__(self, config, frame: ea.Frame, beta: int, seed_path: np.ndarray | None,
                 rng: np.random.Generator):
        self.config, self.frame, self.beta, self.rng = config, frame, beta, rng
        self.breeding = ea.Breeding(size=config.population, elite=config.elite, crossover=config.crossover)
        self.scorer = Scorer(config.alpha, config.stop)
        self.population = seeding.first_population(frame, config, beta, seed_path, rng)

    def stalled(self, history) -> str:
        """The note that ends a run whose best path has not got shorter in the last ``config.stall``
        generations of ``history`` (since the run began or was extended), else ""."""
        if not stalled(history, self.config.stall):
            return ""
        return f"stopped at generation {history[-1].generation + 1}: no shorter path in {self.config.stall}"

    def step(self, sight, source, target, generation: int, generations: int, pool) -> Outcome:
        config = self.config
        t0 = time.perf_counter()
        points = graph_points(self.population, self.frame, source, target)
        visibility = sight.pairs(points)
        t1 = time.perf_counter()
        weights = edge_weights(visibility, points, config.monotone)
        lengths, paths, gaps = self.scorer.population(weights, points)
        order = ranking(lengths, gaps)

        def exact(p) -> np.ndarray:   # the exact source and goal, not their float32 copies
            path = points[p][paths[p]].astype(np.float64)
            path[0], path[-1] = source, target
            return path

        pool.add(exact, lengths, order)
        t2 = time.perf_counter()
        if generation < generations - 1:
            sigma = ea.mutation_sigma(self.frame, config.mutation, generation + 1, generations)
            self.population = ea.next_generation(self.population, order, self.breeding, sigma, self.frame, self.rng)
        t3 = time.perf_counter()
        best = order[0]
        feasible = bool(np.isfinite(lengths[best]))
        best_path = exact(best) if feasible else None
        return Outcome(lengths, float(lengths[best]) if feasible else math.nan, (t1 - t0, t2 - t1, t3 - t2),
                       lambda record: Snapshot.of(record, points, weights[best], best_path, best))

    def move_source(self, source, target, map_size) -> None:
        """The source moved: the waypoints keep their places on the map, the frame turns to it."""
        on_map = self.frame.to_map(self.population)
        self.frame = ea.Frame.between(source, target, map_size)
        self.population = ea.repair(self.frame, self.frame.to_frame(on_map))

    def suggest(self, polylines, room: int) -> None:
        """Each polyline (K, 2) px in place of one of the last ``room`` individuals (never an elite)."""
        for k, polyline in enumerate(polylines[:room]):
            self.population[-1 - k] = seeding.seeded_individuals(self.frame, polyline, 1, self.beta, self.rng)[0]

    def forget(self) -> None:
        """The grid changed: the scores remembered for the old one go."""
        self.scorer.forget()


class LegWise:
    """The leg-wise EA (``legs.py``) on the free ``route`` (K, 2) px with ``beta`` waypoints, for
    ``generations`` generations, on the grid ``grown``."""

    takes_suggestions = False

    def __init__(self, route: np.ndarray, beta: int, grown: np.ndarray, config, rng: np.random.Generator,
                 generations: int):
        self.config = config
        self.legs = legs.Legs(route, beta, grown, config, rng, generations)
        self.beta = beta
        self.one_class = per_grid("no holes", grown, without_holes)

    @property
    def individuals_per_leg(self) -> int:
        return self.legs.size

    def stalled(self, history) -> str:
        """Each leg has its generations (``legs.leg_generations``), except where the map has no holes
        (and ``config.stall`` allows an early stop): every path is in the one homotopy class there,
        so the first generation that holds one is the last, and refinement and the exact polish pull
        it taut (a maze's route, 1,000 waypoints and more, in one generation instead of 20)."""
        if not (self.one_class and self.config.stall > 0 and history and math.isfinite(history[-1].best)):
            return ""
        return (f"stopped at generation {history[-1].generation + 1}: the map has no holes, so every path is "
                "in one homotopy class, and the polish pulls this one taut")

    def step(self, sight, source, target, generation: int, generations: int, pool) -> Outcome:
        found = self.legs.step(sight, self.config.alpha, self.config.stop, time.perf_counter)
        pool.add(lambda _: found.best_path, np.array([found.best_length]), np.array([0]))
        best = found.best_length if math.isfinite(found.best_length) else math.nan   # a leg without a path

        def snapshot(record: GenerationRecord) -> Snapshot:
            return Snapshot(generation=record.generation, waypoints=found.points[:, 1:-1],
                            best_waypoints=found.points[0, 1:-1], best_edges=found.best_edges,
                            best_path=found.best_path, record=record)

        return Outcome(found.lengths, best, found.seconds, snapshot)

    def note(self, turns: int, generations: int) -> str:
        return (f"the route needs {turns} waypoints: beta = {self.beta}, evolved in legs of {legs.LEG} "
                f"waypoints by {self.legs.size} individuals for {generations} generations")
