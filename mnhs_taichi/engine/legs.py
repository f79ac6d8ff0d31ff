"""The EA on a long route, leg by leg (a step beyond the paper, for mazes and long routes).

A route through a maze needs hundreds of waypoints. One graph of them all costs ``beta^2`` line-of-
sight checks per individual and an MNHS search over all of them, and the paper's EA cannot place
hundreds of points at random. So a long route is evolved in legs:

- An individual is the route's ``beta`` waypoints in route order (map px), between source and goal.
- Each generation the waypoint sequence is cut into legs of ``LEG`` waypoints between two *anchors*.
  The anchors are points of the best route so far, the same in every individual, so each leg is a
  small problem of the paper's own kind: MNHS from one anchor to the next on the complete graph of
  the leg's points. An individual's length is the sum of its legs'.
- All legs of all individuals go to the line-of-sight kernel in one launch, and MNHS scores all
  their graphs at once (``mnhs_batch``). The work per generation is ``population x beta / LEG`` graphs
  of ``LEG + 2`` points, 45 checks each: it grows with the route, not with ``beta^2``.
- Since legs share only their anchors, selection runs per leg: each leg's individuals are ranked by
  that leg's length and bred with the paper's operators (``ea.py``: rank scaling, stochastic
  universal sampling, elites, scattered crossover, Gaussian mutation shrinking over the run). The
  best route is the best of every leg, and it is always kept (the elites).
- The cuts move every generation (by ``SHIFT`` waypoints), so an anchor of one generation is a free
  point of a leg in the next, and no waypoint stays pinned. A cut at a waypoint the best route
  skips first moves that waypoint onto the best route, so the best route never gets longer.

Mutation works in each leg's own scale: sigma is the mutation rate times twice the leg's length
along the best route (the paper's frame spans about twice the source-goal distance). Half of the
points a mutation moves then snap to the convex obstacle corner nearest to where they landed
(:class:`Corners`): a shortest path bends only there, so a leg's MNHS can compare routes round either
side of an obstacle at their true lengths, which points a few px off a corner blur.
"""

import math
from dataclasses import dataclass
from itertools import pairwise

import cv2
import numpy as np

from mnhs_taichi.engine import ea
from mnhs_taichi.geometry.polyline import arc_lengths, points_at
from mnhs_taichi.maps.memo import per_grid
from mnhs_taichi.engine.fitness import edge_weights
from mnhs_taichi.search.batch import gaps as search_gaps
from mnhs_taichi.search.batch import BatchResult, mnhs_batch

LEG = 8               # waypoints between two anchors
SHIFT = 3             # how far the cuts move each generation (coprime with LEG: every offset comes round)
LEG_POPULATION = 24   # individuals per leg at most (each leg is a small problem)
GENERATION_SHARE = 5  # the leg-wise EA runs a fifth of the config's generations (the study: 25 x 20
                      # is as good as the paper's 125 x 100)

SNAP = 0.5            # the share of mutated points that snap to the nearest convex corner
SNAP_OFFSET = 0.05    # px into free space from the corner: well clear of the kernel's float32 error


@dataclass(frozen=True)
class LegGeneration:
    """What one generation of :class:`Legs` found: the best route (K, 2) px and its length, every
    individual's length (P,) (inf where a leg has no path), the graph points (P, beta + 2, 2), the
    best route's free leg edges (E, 2, 2) px, and the seconds in the kernel, MNHS and the EA."""

    best_path: np.ndarray
    best_length: float
    lengths: np.ndarray
    points: np.ndarray
    best_edges: np.ndarray
    seconds: tuple[float, float, float]


def _along(polyline: np.ndarray, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random points on ``polyline`` and their arc-length positions, sorted."""
    along = arc_lengths(polyline)
    at = np.sort(rng.uniform(0, along[-1], size=count))
    return points_at(polyline, at, along), at


def route_individual(route: np.ndarray, beta: int, rng: np.random.Generator) -> np.ndarray:
    """(beta, 2) px: the route's turning points and ``beta - turns`` more spread along it, all in
    route order."""
    turns = route[1:-1]
    extra, at = _along(route, max(beta - len(turns), 0), rng)
    points = np.concatenate([turns, extra])[:beta]
    where = np.concatenate([arc_lengths(route)[1:-1], at])[:beta]
    return points[np.argsort(where, kind="stable")]


def leg_cuts(beta: int, generation: int) -> np.ndarray:
    """The anchors of a generation: indices into source, ``beta`` waypoints, goal. Every ``LEG``-th
    waypoint from an offset that moves by ``SHIFT`` each generation, so in any ``LEG`` generations
    in a row each waypoint is an anchor exactly once."""
    offset = 1 + (generation * SHIFT) % LEG
    inner = np.arange(offset, beta + 1, LEG)
    return np.unique(np.concatenate([[0], inner, [beta + 1]]))


class Corners:
    """The convex obstacle corners of ``free`` (lattice points with one blocked cell of four), each
    offset ``SNAP_OFFSET`` px diagonally into free space, and for every lattice point the nearest
    one (OpenCV's distance transform with labels, once per map)."""

    def __init__(self, free: np.ndarray):
        free = np.asarray(free, dtype=bool)
        quad = np.stack([free[:-1, :-1], free[:-1, 1:], free[1:, :-1], free[1:, 1:]], axis=-1)
        convex = (~quad).sum(axis=-1) == 1
        self.count = int(convex.sum())
        if not self.count:
            return
        rows, cols = np.nonzero(convex)
        away = np.array([[1, 1], [-1, 1], [1, -1], [-1, -1]], dtype=np.float64)[np.argmax(~quad[rows, cols], axis=-1)]
        points = np.stack([cols + 1, rows + 1], axis=1).astype(np.float64) + SNAP_OFFSET * away
        _, labels = cv2.distanceTransformWithLabels((~convex).astype(np.uint8), cv2.DIST_L2, 5,
                                                    labelType=cv2.DIST_LABEL_PIXEL)
        lookup = np.zeros((labels.max() + 1, 2))
        lookup[labels[rows, cols]] = points
        self.nearest = lookup[labels]      # (H - 1, W - 1, 2): the nearest corner of lattice point (x + 1, y + 1)

    def snap(self, points: np.ndarray) -> np.ndarray:
        """The nearest convex corner of each point (..., 2) px."""
        if not self.count:
            return points
        rows, cols = self.nearest.shape[:2]
        x = np.clip(np.rint(points[..., 0]).astype(np.int64) - 1, 0, cols - 1)
        y = np.clip(np.rint(points[..., 1]).astype(np.int64) - 1, 0, rows - 1)
        return self.nearest[y, x]


class Legs:
    """The leg-wise EA from a free route (K, 2) px, source first, with ``beta`` waypoints."""

    def __init__(self, route: np.ndarray, beta: int, free: np.ndarray, config, rng: np.random.Generator,
                 generations: int):
        route = np.asarray(route, dtype=np.float64)
        map_size = (free.shape[1], free.shape[0])
        self.corners = per_grid("snap corners", free, Corners)
        self.source, self.target = route[0].copy(), route[-1].copy()
        self.config, self.rng, self.generations = config, rng, generations
        self.frame = ea.Frame.between(self.source, self.target, map_size)   # only for clamping onto the map
        self.size = max(2, min(config.population, LEG_POPULATION))
        self.elite = min(config.elite, self.size - 1)
        self.generation = 0
        self._populate(route, beta)

    def _populate(self, route: np.ndarray, beta: int) -> None:
        """A population from a free route: row 0 the route itself (its turns, the other points
        spread on its segments), the rest copies of it mutated as in :meth:`_breed`."""
        first = route_individual(np.asarray(route, dtype=np.float64), beta, self.rng)
        waypoints = np.repeat(first[None], self.size, axis=0)
        spacing = np.hypot(*np.diff(route, axis=0).T).sum() / (beta + 1)
        moved = self.rng.normal(scale=self.config.mutation * 2 * LEG * spacing, size=waypoints[1:].shape)
        waypoints[1:] += moved
        snap = np.zeros(waypoints.shape[:2], dtype=bool)
        snap[1:] = self.rng.random(waypoints[1:].shape[:2]) < SNAP
        waypoints[snap] = self.corners.snap(waypoints[snap])
        self.points = np.concatenate([np.repeat(self.source[None, None], self.size, 0),
                                      self.frame.clamp(waypoints),
                                      np.repeat(self.target[None, None], self.size, 0)], axis=1)
        # The vertices of row 0's route (row 0 is the best individual of every leg).
        self.on_route = np.ones(beta + 2, dtype=bool)

    @property
    def beta(self) -> int:
        return self.points.shape[1] - 2

    def _anchor(self, cuts: np.ndarray) -> None:
        """Put every cut on row 0's route (moving a skipped waypoint onto the segment that skips it)
        and give it to every individual."""
        best = self.points[0]
        route = np.flatnonzero(self.on_route)
        for t in cuts[~self.on_route[cuts]]:
            k = np.searchsorted(route, t)
            a, b = route[k - 1], route[k]
            best[t] = best[a] + (t - a) / (b - a) * (best[b] - best[a])
        self.on_route[cuts] = True
        self.points[:, cuts] = best[cuts]

    def step(self, sight, alpha: int, stop: str, clock) -> LegGeneration:
        """One generation; ``clock()`` is the timer (seconds)."""
        t0 = clock()
        cuts = leg_cuts(self.beta, self.generation)
        self._anchor(cuts)
        n_legs, size, n = len(cuts) - 1, self.size, LEG + 2
        # index[l, j]: the point of leg l's j-th graph vertex; short legs repeat their first anchor.
        index = np.empty((n_legs, n), dtype=np.int64)
        for leg, (lo, hi) in enumerate(pairwise(cuts)):
            own = np.arange(lo, hi + 1)
            index[leg] = np.concatenate([np.full(n - len(own), lo), own])
        graphs = self.points[:, index].transpose(1, 0, 2, 3).reshape(n_legs * size, n, 2)
        # A leg's individuals converge, so many of its graphs are copies (some 30 % on a maze route):
        # each distinct graph is looked at and searched once.
        flat = np.ascontiguousarray(graphs.reshape(len(graphs), -1))
        rows = flat.view(np.dtype((np.void, flat.itemsize * flat.shape[1]))).ravel()   # each graph's bytes
        _, first, copy_of = np.unique(rows, return_index=True, return_inverse=True)
        distinct = graphs[first]
        kernel_points = distinct.astype(np.float32)
        visibility = sight.pairs(kernel_points)
        t1 = clock()
        weights = edge_weights(visibility, kernel_points, monotone=False)
        found = mnhs_batch(weights, distinct, 0, n - 1, alpha=alpha, stop=stop)
        gaps = search_gaps(weights, distinct, found)[copy_of].reshape(n_legs, size)
        found = BatchResult(found.cost[copy_of], found.parent[copy_of], found.reached[copy_of], found.source,
                            found.target)
        weights = weights[copy_of]
        cost = found.cost.reshape(n_legs, size)
        orders = [np.lexsort((np.where(np.isfinite(c), c, g), ~np.isfinite(c))) for c, g in zip(cost, gaps)]
        winners = np.array([order[0] for order in orders])
        t2 = clock()
        lengths = cost.sum(axis=0)
        best_length = float(cost[np.arange(n_legs), winners].sum())
        snapshot_points = self.points.copy()
        path, edges = self._best_route(index, winners, found, weights.reshape(n_legs, size, n, n), cuts)
        self._breed(cuts, orders)
        self.generation += 1
        t3 = clock()
        return LegGeneration(path, best_length, lengths, snapshot_points, edges, (t1 - t0, t2 - t1, t3 - t2))

    def _best_route(self, index, winners, found, weights, cuts) -> tuple[np.ndarray, np.ndarray]:
        """The best route (each leg's winner's path) and its legs' free edges. Each winner's path
        vertices are put in path order on the indices they hold, so that row 0's route, once the
        winners are its elites, visits its waypoints in index order (``_anchor`` relies on it)."""
        pieces, edges = [self.source[None]], []
        self.on_route[:] = False
        self.on_route[cuts] = True
        for leg, p in enumerate(winners):
            own = self.points[p, index[leg]]
            i, j = np.nonzero(np.triu(np.isfinite(weights[leg, p]), 1))
            edges.append(np.stack([own[i], own[j]], axis=1))
            lo, hi = cuts[leg], cuts[leg + 1]
            vertices = found.path(leg * self.size + p)
            inner = index[leg][vertices[1:-1]]
            inner = inner[inner > lo]                      # a short leg's copies of its first anchor
            held = np.sort(inner)
            self.points[p, held] = self.points[p, inner]
            self.on_route[held] = True
            pieces.append(self.points[p, np.concatenate([held, [hi]])])
        return np.concatenate(pieces), np.concatenate(edges)

    def _breed(self, cuts: np.ndarray, orders: list[np.ndarray]) -> None:
        """Each leg's inner waypoints bred from that leg's ranking (elites first, so row 0 stays the
        best route). The random draws are made leg by leg in the operators' order, the arithmetic
        for all legs of one length at once (the same numbers as leg by leg)."""
        shrink = 1.0 - self.generation / max(self.generations, 1)
        breeding = ea.Breeding(size=self.size, elite=self.elite, crossover=self.config.crossover)
        pairs, n_parents = breeding.n_crossover, breeding.n_parents
        legs = [(lo, hi, order) for (lo, hi), order in zip(pairwise(cuts), orders) if hi - lo >= 2]
        draws = []
        for lo, hi, _ in legs:
            width = hi - lo - 1
            draws.append((*ea.universal_draws(n_parents, self.rng), self.rng.random((pairs, width)),
                          *ea.mutation_draws((self.size - self.elite - pairs, width, 2), self.rng),
                          self.rng.random((self.size - self.elite - pairs, width))))
        by_width: dict[int, list[int]] = {}
        for k, (lo, hi, _) in enumerate(legs):
            by_width.setdefault(hi - lo - 1, []).append(k)
        for width, group in by_width.items():
            self._breed_legs([legs[k] for k in group], [draws[k] for k in group], width, shrink, breeding)

    def _breed_legs(self, legs, draws, width: int, shrink: float, breeding: ea.Breeding) -> None:
        """:meth:`_breed` for legs of ``width`` inner waypoints each, with their draws."""
        pairs, n_parents = breeding.n_crossover, breeding.n_parents
        first, shuffle, coins, move_coins, forced, normal, snap_coins = (np.stack(d) for d in zip(*draws))
        los = np.array([lo for lo, _, _ in legs])
        columns = los[:, None] + 1 + np.arange(width)                     # (L, width)
        inner = self.points[:, columns].transpose(1, 0, 2, 3)              # (L, size, width, 2)
        best = self.points[0]
        steps = np.diff(best[los[:, None] + np.arange(width + 2)], axis=1)   # anchor to anchor, best route
        spans = np.hypot(steps[..., 0], steps[..., 1]).sum(axis=1)
        sigma = (self.config.mutation * 2 * spans * shrink)[:, None, None, None]
        order = np.stack([o for _, _, o in legs])
        ranks = np.empty(order.shape)
        np.put_along_axis(ranks, order, np.arange(1, self.size + 1, dtype=np.float64)[None], axis=1)
        parents = ea.universal_pick(ea.rank_scaling(ranks, n_parents), n_parents, first, shuffle)
        pick = np.arange(len(legs))[:, None]
        crossed = ea.crossover_from(inner[pick, parents[:, 0:2 * pairs:2]],
                                    inner[pick, parents[:, 1:2 * pairs:2]], coins)
        chosen = inner[pick, parents[:, 2 * pairs:]]
        mutants = ea.mutation_from(chosen, sigma, move_coins, forced, normal)
        snap = (mutants != chosen).any(axis=-1) & (snap_coins < SNAP)
        mutants[snap] = self.corners.snap(mutants[snap])
        children = self.frame.clamp(np.concatenate([crossed, mutants], axis=1))
        bred = np.concatenate([inner[pick, order[:, :breeding.elite]], children], axis=1)   # (L, size, w, 2)
        self.points[:, columns] = bred.transpose(1, 0, 2, 3)


def leg_generations(config) -> int:
    """How many generations the leg-wise EA runs: a fifth of the config's (the paper's 100: 20), so a
    longer run asked for is still a longer run."""
    return max(1, math.ceil(config.generations / GENERATION_SHARE))
