"""Seeding the EA from a coarse-grid MNHS path: how the planner solves mazes and switchbacks.

Five random points almost never connect start and goal through a maze, and the paper's EA has
nothing to climb while no individual is feasible. So before the EA starts, grid MNHS (the same
search as on an individual's graph, one neuron) runs on a coarse copy of the map: a coarse cell of
``k x k`` px is free only when all its pixels are, so every coarse move is a free segment on the real
map. The moves are 16-connected (straight, diagonal and (2, 1)), whose lengths are within 2.7 % of
Euclidean (8-connected: 8.2 %), so the route's class is chosen by a closer measure. The coarse path
is then string-pulled (``refine.shortcut``: each waypoint joined to the farthest later one in line
of sight), which leaves the few waypoints where the route turns. When they are at most ``beta``
they seed part of the population (:func:`seeded_individuals`); a longer route is evolved leg by leg
(``legs.py``), or with ``legs=False`` ``beta`` grows to fit it (:func:`waypoints`, the one beta rule). The EA and
MNHS then optimise as usual; the random individuals still compete.

``k`` is chosen so the coarse grid has at most ``COARSE_CELLS`` cells on its long side, and halves
down to 1 (the map itself) when the coarse grid closes a narrow corridor.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mnhs_taichi.engine import ea
from mnhs_taichi.geometry.polyline import arc_lengths, points_at
from mnhs_taichi.maps.grid import coarse_grid
from mnhs_taichi.search.mnhs import mnhs_grid
from mnhs_taichi.engine.refine import shortcut
from mnhs_taichi.sight import Sight

COARSE_CELLS = 192
GROWTH = 1.25
_PULL_WINDOW = 512
_ENDPOINT_CANDIDATES = 64
_JITTER = 2.0


@dataclass(frozen=True)
class SeedPath:
    """A free polyline from start to goal (``points`` (K, 2) px) and its interior ``waypoints``;
    ``cells`` (N, 2): the coarse cells (x, y) of the grid route it was pulled from, ``factor`` px a
    coarse cell."""

    points: np.ndarray
    cells: np.ndarray | None = None
    factor: int = 1

    @property
    def waypoints(self) -> np.ndarray:
        return self.points[1:-1]


def attach(sight: Sight, coarse: np.ndarray, factor: int, point: np.ndarray) -> tuple[int, int] | None:
    """The coarse cell (x, y) for ``point``: its own when free, else the nearest visible free one."""
    x, y = int(point[0] // factor), int(point[1] // factor)
    if coarse[y, x]:
        return x, y
    rows, cols = np.nonzero(coarse)
    centres = (np.stack([cols, rows], axis=1) + 0.5) * factor
    nearest = np.argsort(np.hypot(*(centres - point).T), kind="stable")[:_ENDPOINT_CANDIDATES]
    visible = sight.segments(np.repeat(point[None], len(nearest), axis=0), centres[nearest])
    hits = nearest[visible]
    return (int(cols[hits[0]]), int(rows[hits[0]])) if len(hits) else None


def seed_path(sight: Sight, start: np.ndarray, goal: np.ndarray,
              interrupt: Callable[[], bool] | None = None) -> SeedPath | None:
    """A string-pulled free path start -> goal (px) on ``sight.free``, or None when none is found.

    One neuron (A*): the seed needs only a route, and every extra neuron multiplies the cells a grid
    search expands (``benchmarks/mnhs.py`` measures by how much). ``interrupt`` is handed to the
    grid search (:class:`~mnhs_taichi.search.mnhs.SearchInterrupted`)."""
    free = sight.free
    factor = max(1, int(np.ceil(max(free.shape) / COARSE_CELLS)))
    while True:
        coarse = coarse_grid(free, factor)
        ends = [attach(sight, coarse, factor, p) for p in (start, goal)]
        found = None if None in ends else coarse_route(sight, coarse, factor, start, goal, ends, interrupt)
        if found is not None:
            return found
        if factor == 1:
            return None
        factor //= 2


def coarse_route(sight: Sight, coarse: np.ndarray, factor: int, start, goal, ends,
                 interrupt=None) -> SeedPath | None:
    """The 16-connected route between the coarse cells ``ends`` on ``coarse``, string-pulled."""
    found = mnhs_grid(coarse, ends[0], ends[1], alpha=1, connectivity=16, interrupt=interrupt)
    if not found.found:
        return None
    centres = (found.path.astype(np.float64) + 0.5) * factor
    polyline = np.concatenate([start[None], centres, goal[None]])
    return SeedPath(shortcut(sight, polyline, lookahead=_PULL_WINDOW), found.path, factor)


def waypoints(config, turns: int) -> tuple[int, bool, str | None]:
    """The one beta rule: for a seed path with ``turns`` waypoints, ``(beta, leg_wise, note)``.

    - ``turns <= config.beta``: the config's beta, one graph per individual (the paper);
    - more, with ``config.legs`` (default): the route is evolved leg by leg (``legs.py``) with beta
      = ``GROWTH`` x turns; legs of 8 waypoints hold any route, so ``beta_max``, the cap on one
      graph, does not apply;
    - more, without legs: beta grows to ``GROWTH`` x turns but at most ``beta_max`` (with
      ``grow_beta``), and where the route does not fit, the seed path, refined, is the fallback.

    ``beta`` is the effective value a run reports (``PlanResult.beta``, the recording's config).
    """
    if legs_needed(config, turns):
        return leg_beta(config, turns), True, None
    beta, beta_max = config.beta, config.beta_max
    if not config.grow_beta or turns <= beta:
        return beta, False, None
    grown = max(beta, min(int(math.ceil(GROWTH * turns)), beta_max))
    if turns > grown:
        return grown, False, (f"the route needs {turns} waypoints, more than beta_max = {beta_max}: beta grown "
                              f"from {beta} to {grown}; the EA cannot hold the route, so the seed path, "
                              "refined, is the fallback")
    return grown, False, f"beta grown from {beta} to {grown} to fit the seed path's {turns} waypoints"


def leg_beta(config, turns: int) -> int:
    """The leg-wise EA's beta for a route with ``turns`` waypoints: ``GROWTH`` x turns, at least the
    config's (a restarted route keeps the leg-wise EA even when it has become short)."""
    return max(config.beta, int(math.ceil(GROWTH * turns)))


def legs_needed(config, turns: int) -> bool:
    """Whether a seed path with ``turns`` waypoints is evolved leg by leg: when it needs more than
    the config's ``beta`` (the paper's 5), which one graph per individual would have to grow to."""
    return bool(config.legs) and turns > config.beta


def first_population(frame: ea.Frame, config, beta: int, seed: np.ndarray | None,
                     rng: np.random.Generator) -> np.ndarray:
    """The first population (P, beta, 2): random, with ``config.seed_fraction`` of it seeded from
    the free polyline ``seed`` (px) when there is one."""
    population = ea.random_population(frame, config.population, beta, rng)
    if seed is not None:
        count = min(config.population, int(math.ceil(config.seed_fraction * config.population)))
        population[:count] = seeded_individuals(frame, seed, count, beta, rng)
    return population


def seeded_individuals(frame: ea.Frame, polyline: np.ndarray, count: int, beta: int,
                       rng: np.random.Generator) -> np.ndarray:
    """``count`` individuals (count, beta, 2) in ``frame`` from a free polyline: its turning points,
    the rest of the ``beta`` points spread along it; all but the first jittered by a few px."""
    turns = polyline[1:-1]
    spare = beta - len(turns)
    cumulative = arc_lengths(polyline)
    individuals = []
    for k in range(count):
        along = np.sort(rng.uniform(0, cumulative[-1], size=max(spare, 0)))
        extra = points_at(polyline, along, cumulative)
        points = np.concatenate([turns[:beta], extra]).reshape(beta, 2)
        if k:
            points = points + rng.normal(scale=_JITTER, size=points.shape)
        individuals.append(frame.to_frame(points))
    return ea.repair(frame, np.asarray(individuals))
