"""The fused planner (sections IV-V): the EA places waypoints, the kernel builds every graph, MNHS
scores them.

Per generation: decode the population (P, beta, 2) to map points with source and goal added, one
``pair_visibility`` launch for the whole population, MNHS on each individual's graph, rank, breed.
Beyond the paper, and each switchable in :class:`PlannerConfig`: part of the first population is
seeded from a coarse-grid MNHS path (``seed_fraction``, see ``seeding.py``), ``beta`` grows to fit
that path's waypoints (``grow_beta``), and the final best path is pulled taut with exact checks
(``refine``, see ``refine.py``). The reported path has always passed the float64 reference.

Fitness of an individual with no source-goal path: it ranks below every feasible one, and among
the infeasible, by the gap between the vertices reachable from the source and those that reach the
goal (the shortest distance between the two sets, px): a smaller gap is closer to a connection.

The planner never imports Rerun; an observer (``recorder``) gets numpy snapshots.
"""

import enum
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from mnhs_taichi import ea
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.grid import cell_centre, inflate, resolve_endpoints
from mnhs_taichi.maps import GridMap
from mnhs_taichi.mnhs import STOPS, mnhs_graph, mnhs_grid

PLANNERS = ("ea", "mnhs")


class ConfigError(ValueError):
    """A planner parameter out of range."""


class PlanStatus(enum.Enum):
    FOUND = "found"
    NO_PATH = "no path"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True, kw_only=True)
class PlannerConfig:
    """Planner parameters; the defaults are the paper's (section VI) where it has them.

    alpha: MNHS neurons (paper 2). beta: waypoints per individual (paper 5). population (125),
    generations (100), elite (2), crossover: fraction of non-elite children by crossover (0.78),
    mutation: mutation rate, the Gaussian scale as a share of the frame's extent (0.06).
    radius: robot radius, px (0 = point robot). monotone: keep only forward edges (section IV-A).
    stop: MNHS stopping rule, "optimal" or "first". planner: "ea" (the fused planner) or "mnhs"
    (grid MNHS alone). seed_fraction: share of the first population seeded from a coarse-grid
    path (0 = the paper's random start). grow_beta: let beta grow to the seed path's waypoint
    count. refine: pull the final path taut.
    """

    alpha: int = 2
    beta: int = 5
    population: int = 125
    generations: int = 100
    elite: int = 2
    crossover: float = 0.78
    mutation: float = 0.06
    radius: float = 0.0
    monotone: bool = False
    stop: str = "optimal"
    planner: str = "ea"
    seed_fraction: float = 0.2
    grow_beta: bool = True
    beta_max: int = 64
    refine: bool = True

    def __post_init__(self):
        problems = validate_config(asdict(self))
        if problems:
            raise ConfigError(problems[0])


def validate_config(values: dict) -> list[str]:
    """Every problem with a set of PlannerConfig values, as one-line messages."""
    def integer(name, low):
        v = values[name]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            out.append(f"{name} must be an integer >= {low}, got {v!r}")
            return False
        return True

    def fraction(name):
        v = values[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
            out.append(f"{name} must be in [0, 1], got {v!r}")

    out: list[str] = []
    integer("alpha", 1)
    integer("beta", 1)
    pop_ok = integer("population", 2)
    integer("generations", 1)
    integer("beta_max", 1)
    if integer("elite", 0) and pop_ok and values["elite"] >= values["population"]:
        out.append(f"elite must be in [0, population) = [0, {values['population']}), got {values['elite']}")
    fraction("crossover")
    fraction("mutation")
    fraction("seed_fraction")
    radius = values["radius"]
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not (0 <= radius < math.inf):
        out.append(f"radius must be a finite number >= 0, got {radius!r}")
    if values["stop"] not in STOPS:
        out.append(f"stop must be one of {', '.join(STOPS)}, got {values['stop']!r}")
    if values["planner"] not in PLANNERS:
        out.append(f"planner must be one of {', '.join(PLANNERS)}, got {values['planner']!r}")
    return out


@dataclass(frozen=True)
class GenerationRecord:
    """One generation of the history: lengths px (nan when none is feasible), times s."""

    generation: int
    best: float
    mean: float
    feasible_share: float
    t_kernel: float
    t_mnhs: float
    t_ea: float


@dataclass(frozen=True)
class Problem:
    """What the planner solves, handed to the observer before the first generation."""

    free: np.ndarray
    base_free: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    source: np.ndarray
    target: np.ndarray
    config: PlannerConfig
    seed: int
    beta: int
    name: str


@dataclass(frozen=True)
class Snapshot:
    """One generation as the observer sees it. Points px (x, y); ``best_*`` from the best individual."""

    generation: int
    waypoints: np.ndarray        # (P, beta, 2) every waypoint of every individual
    best_waypoints: np.ndarray   # (beta, 2)
    best_edges: np.ndarray       # (E, 2, 2) the best individual's free edges
    best_path: np.ndarray        # (K, 2), empty when no individual is feasible
    record: GenerationRecord


@dataclass(frozen=True)
class PlanResult:
    """``path`` (K, 2) float64 px from the start centre to the goal centre; ``length`` px."""

    path: np.ndarray
    length: float
    feasible: bool
    status: PlanStatus
    history: list[GenerationRecord]
    start: tuple[int, int]
    goal: tuple[int, int]
    beta: int
    timings: dict[str, float]
    seed: int
    config: PlannerConfig
    search: object = None
    ea_length: float = math.nan
    notes: list[str] = field(default_factory=list)


def _notify(recorder, method: str, *args) -> None:
    handler = getattr(recorder, method, None) if recorder is not None else None
    if handler is not None:
        handler(*args)


def _graph_points(population: np.ndarray, frame: ea.Frame, source, target) -> np.ndarray:
    """(P, beta + 2, 2) float32 map points: source, the waypoints, goal."""
    count = len(population)
    first = np.broadcast_to(np.asarray(source, np.float64), (count, 1, 2))
    last = np.broadcast_to(np.asarray(target, np.float64), (count, 1, 2))
    return np.concatenate([first, frame.to_map(population), last], axis=1).astype(np.float32)


class _Scorer:
    """MNHS on each individual's graph: (length, vertex path, gap), remembered by the points.

    A failed search has discovered exactly the vertices reachable from the source; one more search
    on the reversed graph finds those that reach the goal. The gap is the shortest distance between
    the two sets (px), 0 when the individual is feasible.
    """

    def __init__(self, alpha: int, stop: str):
        self.alpha, self.stop = alpha, stop
        self.memo: dict[bytes, tuple[float, np.ndarray, float]] = {}

    def __call__(self, adj: np.ndarray, points: np.ndarray) -> tuple[float, np.ndarray, float]:
        # On one map the graph is a function of the points, so they are an exact (and small) key.
        key = points.tobytes()
        hit = self.memo.get(key)
        if hit is None:
            goal = len(adj) - 1
            found = mnhs_graph(adj, points, 0, goal, alpha=self.alpha, stop=self.stop)
            gap = 0.0
            if not found.found:
                back = mnhs_graph(adj.T, points, goal, 0, alpha=self.alpha, stop=self.stop)
                near, far = points[found.order].astype(np.float64), points[back.order].astype(np.float64)
                gap = float(np.min(np.hypot(*(near[:, None] - far[None]).transpose(2, 0, 1))))
            hit = (found.cost, found.path, gap)
            if len(self.memo) > 20_000:
                self.memo.clear()
            self.memo[key] = hit
        return hit


def plan(m: GridMap, start=None, goal=None, config: PlannerConfig = PlannerConfig(), seed: int = 0,
         recorder=None, should_stop: Callable[[], bool] | None = None) -> PlanResult:
    """Plan a path on map ``m`` from cell ``start`` to cell ``goal`` ((x, y) ints; None = defaults).

    ``recorder``: an observer with any of ``on_start(Problem)``, ``on_generation(Snapshot)``,
    ``on_finish(PlanResult)``. ``should_stop``: polled after each generation; when it returns True
    the run ends there with status INTERRUPTED (the best path so far still counts if it is valid).
    Raises ``EndpointError`` for a start or goal off the map or not free.
    """
    t_begin = time.perf_counter()
    free = inflate(m.free, config.radius)
    start, goal = resolve_endpoints(free, start, goal, base_free=m.free)
    source, target = cell_centre(start), cell_centre(goal)
    if config.planner == "mnhs":
        return _plan_grid(m, free, start, goal, config, seed, recorder, t_begin)

    from mnhs_taichi.seeding import seed_path
    from mnhs_taichi.visibility import LineOfSight

    rng = np.random.default_rng(seed)
    timings = {"seed": 0.0, "kernel": 0.0, "mnhs": 0.0, "ea": 0.0, "refine": 0.0, "validate": 0.0}
    notes: list[str] = []
    t0 = time.perf_counter()
    sight = LineOfSight(free)
    timings["prepare"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    seeded = seed_path(sight, source, target) if config.seed_fraction > 0 else None
    timings["seed"] = time.perf_counter() - t0
    beta = config.beta
    if seeded is not None and config.grow_beta and len(seeded.waypoints) > beta:
        turns = len(seeded.waypoints)
        beta = max(config.beta, min(int(math.ceil(1.25 * turns)), config.beta_max))
        if beta != config.beta:
            notes.append(f"beta grown from {config.beta} to {beta} to fit the seed path's {turns} waypoints")
        if turns > beta:
            notes.append(f"the route needs {turns} waypoints, more than beta_max = {config.beta_max}: the EA "
                         "cannot hold it, so the seed path, refined, is the fallback")
    frame = ea.Frame.between(source, target, (m.width, m.height))
    population = ea.random_population(frame, config.population, beta, rng)
    if seeded is not None:
        population[: _seed_count(config)] = _seeded(frame, seeded.points, _seed_count(config), beta, rng)
    breeding = ea.Breeding(size=config.population, elite=config.elite, crossover=config.crossover)
    problem = Problem(free, m.free, start, goal, source, target, config, seed, beta, m.name)
    _notify(recorder, "on_start", problem)

    scorer = _Scorer(config.alpha, config.stop)
    history: list[GenerationRecord] = []
    best_len, best_path = math.inf, None
    status = PlanStatus.NO_PATH
    for generation in range(config.generations):
        t0 = time.perf_counter()
        points = _graph_points(population, frame, source, target)
        adj = sight.pairs(points)
        if config.monotone:
            adj = np.where(np.triu(np.ones(adj.shape[1:], dtype=bool)), adj, np.inf)
        t1 = time.perf_counter()
        lengths = np.full(config.population, np.inf)
        gap = np.zeros(config.population)
        paths: dict[int, np.ndarray] = {}
        for p in range(config.population):
            lengths[p], paths[p], gap[p] = scorer(adj[p], points[p])
        feasible = np.isfinite(lengths)
        t2 = time.perf_counter()
        order = np.lexsort((np.where(feasible, lengths, gap), ~feasible))
        best = order[0]
        if feasible[best] and lengths[best] < best_len:
            best_len, best_path = float(lengths[best]), points[best][paths[best]].astype(np.float64)
        share = float(feasible.mean())
        record = GenerationRecord(generation, float(lengths[best]) if feasible[best] else math.nan,
                                  float(lengths[feasible].mean()) if feasible.any() else math.nan,
                                  share, t1 - t0, t2 - t1, 0.0)
        if recorder is not None:
            _notify(recorder, "on_generation", _snapshot(record, points, best, adj[best],
                                                          paths[best] if feasible[best] else None))
        timings["kernel"] += t1 - t0
        timings["mnhs"] += t2 - t1
        stop = should_stop is not None and should_stop()
        t3 = time.perf_counter()
        if not stop and generation < config.generations - 1:
            sigma = ea.mutation_sigma(frame, config.mutation, generation + 1, config.generations)
            population = ea.next_generation(population, order, breeding, sigma, frame, rng)
        t_ea = time.perf_counter() - t3
        timings["ea"] += t_ea
        history.append(GenerationRecord(**{**asdict(record), "t_ea": t_ea}))
        if stop:
            status = PlanStatus.INTERRUPTED
            break

    # The EA's best path first (its length is reported as the EA's), then the seed path as a fallback.
    candidates = [np.zeros((0, 2)) if best_path is None else best_path]
    if seeded is not None:
        candidates.append(seeded.points)
    path, ea_length = _final_path(sight, candidates, config.refine, timings)
    feasible_result = path is not None
    if status is not PlanStatus.INTERRUPTED:
        status = PlanStatus.FOUND if feasible_result else PlanStatus.NO_PATH
    timings["total"] = time.perf_counter() - t_begin
    result = PlanResult(
        path=path if feasible_result else np.zeros((0, 2)), length=path_length(path) if feasible_result else math.inf,
        feasible=feasible_result, status=status, history=history, start=start, goal=goal, beta=beta,
        timings=timings, seed=seed, config=config, ea_length=ea_length, notes=notes)
    _notify(recorder, "on_finish", result)
    return result


def _seed_count(config: PlannerConfig) -> int:
    return min(config.population, int(math.ceil(config.seed_fraction * config.population)))


def _seeded(frame: ea.Frame, polyline: np.ndarray, count: int, beta: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` individuals from a free polyline: its turning points, the rest of the ``beta``
    points spread along it; all but the first jittered by a few px."""
    turns = polyline[1:-1]
    spare = beta - len(turns)
    individuals = []
    segment_len = np.hypot(*np.diff(polyline, axis=0).T)
    cumulative = np.concatenate([[0.0], np.cumsum(segment_len)])
    for k in range(count):
        along = np.sort(rng.uniform(0, cumulative[-1], size=max(spare, 0)))
        extra = np.stack([np.interp(along, cumulative, polyline[:, 0]), np.interp(along, cumulative, polyline[:, 1])], 1)
        points = np.concatenate([turns[:beta], extra]).reshape(beta, 2)
        if k:
            points = points + rng.normal(scale=2.0, size=points.shape)
        individuals.append(frame.to_frame(points))
    return ea.repair(frame, np.asarray(individuals))


def _snapshot(record: GenerationRecord, points: np.ndarray, best: int, adj: np.ndarray, path_ids) -> Snapshot:
    own = points[best].astype(np.float64)
    i, j = np.nonzero(np.triu(np.isfinite(adj), 1))
    return Snapshot(
        generation=record.generation,
        waypoints=points[:, 1:-1].copy(),
        best_waypoints=own[1:-1],
        best_edges=np.stack([own[i], own[j]], axis=1),
        best_path=np.zeros((0, 2)) if path_ids is None else own[path_ids],
        record=record,
    )


def _final_path(sight, candidates: list[np.ndarray], refine: bool, timings: dict):
    """The shortest candidate that passes the float64 check (each refined when asked), and the EA's
    own length (candidate 0). A candidate that fails the check is dropped, never repaired."""
    from mnhs_taichi.refine import refine as tighten

    free = sight.free
    best, ea_length = None, math.nan
    for k, path in enumerate(candidates):
        t0 = time.perf_counter()
        valid = validate_path(free, path)
        timings["validate"] += time.perf_counter() - t0
        if not valid:
            continue
        if k == 0:
            ea_length = path_length(path)
        if refine:
            t0 = time.perf_counter()
            path = tighten(sight, path)
            timings["refine"] += time.perf_counter() - t0
            t0 = time.perf_counter()
            valid = validate_path(free, path)
            timings["validate"] += time.perf_counter() - t0
            if not valid:
                raise AssertionError("refine() returned a path that fails the float64 check")
        if best is None or path_length(path) < path_length(best):
            best = path
    return best, ea_length


def _plan_grid(m: GridMap, free, start, goal, config: PlannerConfig, seed: int, recorder, t_begin) -> PlanResult:
    """``planner="mnhs"``: grid MNHS alone (8-connected), the paper's section III on the map itself."""
    problem = Problem(free, m.free, start, goal, cell_centre(start), cell_centre(goal), config, seed, 0, m.name)
    _notify(recorder, "on_start", problem)
    t0 = time.perf_counter()
    found = mnhs_grid(free, start, goal, alpha=config.alpha, connectivity=8, stop=config.stop,
                      record=recorder is not None)
    t_search = time.perf_counter() - t0
    path = cell_centre(found.path) if found.found else np.zeros((0, 2))
    t0 = time.perf_counter()
    valid = found.found and validate_path(free, path)
    timings = {"mnhs": t_search, "validate": time.perf_counter() - t0}
    timings["total"] = time.perf_counter() - t_begin
    result = PlanResult(
        path=path if valid else np.zeros((0, 2)), length=path_length(path) if valid else math.inf,
        feasible=valid, status=PlanStatus.FOUND if valid else PlanStatus.NO_PATH, history=[],
        start=start, goal=goal, beta=0, timings=timings, seed=seed, config=config, search=found)
    _notify(recorder, "on_finish", result)
    return result
