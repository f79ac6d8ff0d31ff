"""The evolutionary algorithm of section IV: individuals, the rotated frame, and the operators.

An individual is ``beta`` waypoints ``(u, v)`` in the rotated frame of figure 3, whose ``u`` axis
runs from source to goal and ``v`` axis is perpendicular; a population is one array
``(P, beta, 2)``. The frame's bounds are the map rectangle rotated into it; a decoded point off the
map is moved back onto it (and written back, so genotype and phenotype agree), and the points are
kept sorted by ``u``.

The operators follow MATLAB's GA toolbox, which the paper used: rank fitness scaling
(expectation proportional to 1/sqrt(rank)), stochastic universal sampling with the parents
shuffled afterwards, elite count, crossover fraction (the share of non-elite children made by
scattered crossover, here of whole points), and Gaussian point mutation whose scale is the
mutation rate times the frame's extent, shrinking linearly to 0 over the run (``mutationgaussian``
with Shrink = 1). Every operator is a plain function of arrays and a ``numpy.random.Generator``.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Frame:
    """The source-goal frame: ``origin`` (x, y) px, unit axes ``u`` (to the goal) and ``v``."""

    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    map_size: tuple[int, int]

    @classmethod
    def between(cls, source, goal, map_size: tuple[int, int]) -> "Frame":
        """The frame of figure 3 for a map of ``map_size`` (width, height) px."""
        source = np.asarray(source, dtype=np.float64)
        direction = np.asarray(goal, dtype=np.float64) - source
        norm = np.hypot(*direction)
        u = direction / norm if norm > 0 else np.array([1.0, 0.0])
        v = np.array([-u[1], u[0]])
        width, height = map_size
        corners = np.array([[0, 0], [width, 0], [0, height], [width, height]], dtype=np.float64)
        local = np.stack([(corners - source) @ u, (corners - source) @ v], axis=1)
        return cls(source, u, v, local.min(axis=0), local.max(axis=0), (width, height))

    @property
    def extent(self) -> np.ndarray:
        return self.upper - self.lower

    def to_map(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=np.float64)
        return self.origin + uv[..., :1] * self.u + uv[..., 1:] * self.v

    def to_frame(self, xy: np.ndarray) -> np.ndarray:
        d = np.asarray(xy, dtype=np.float64) - self.origin
        return np.stack([d @ self.u, d @ self.v], axis=-1)

    def clamp(self, xy: np.ndarray) -> np.ndarray:
        """Points moved back onto the map: into [0.5, W - 0.5] x [0.5, H - 0.5] px."""
        width, height = self.map_size
        return np.clip(xy, [0.5, 0.5], [width - 0.5, height - 0.5])


def repair(frame: Frame, population: np.ndarray) -> np.ndarray:
    """Clamp every point onto the map and sort each individual's points by u: (P, beta, 2) frame."""
    population = frame.to_frame(frame.clamp(frame.to_map(population)))
    order = np.argsort(population[..., 0], axis=1, kind="stable")
    return np.take_along_axis(population, order[..., None], axis=1)


def random_population(frame: Frame, size: int, beta: int, rng: np.random.Generator) -> np.ndarray:
    """``size`` individuals of ``beta`` points uniform in the frame's bounds, repaired."""
    points = rng.uniform(frame.lower, frame.upper, size=(size, beta, 2))
    return repair(frame, points)


def rank_scaling(ranks: np.ndarray, n_parents: int) -> np.ndarray:
    """MATLAB ``fitscalingrank``: expectation 1/sqrt(rank) (rank 1 = best), summing to ``n_parents``
    (along the last axis: one population a row)."""
    raw = 1.0 / np.sqrt(np.asarray(ranks, dtype=np.float64))
    return raw * (n_parents / raw.sum(axis=-1, keepdims=True))


def stochastic_universal(expectation: np.ndarray, n_parents: int, rng: np.random.Generator) -> np.ndarray:
    """MATLAB ``selectionstochunif``: ``n_parents`` equally spaced pointers on the expectation wheel.

    Individual i is chosen floor(e_i) or ceil(e_i) times. The parents come back shuffled, as
    MATLAB's ``stepGA`` shuffles them, so that pairs for crossover are not neighbours on the wheel.
    """
    if n_parents == 0:
        return np.zeros(0, dtype=np.int64)
    return universal_pick(expectation, n_parents, *universal_draws(n_parents, rng))


def universal_draws(n_parents: int, rng: np.random.Generator) -> tuple[float, np.ndarray]:
    """What :func:`stochastic_universal` draws: the wheel's first pointer and the shuffle."""
    return rng.uniform(0.0, 1.0 / n_parents), rng.permutation(n_parents)


def universal_pick(expectation: np.ndarray, n_parents: int, first, shuffle: np.ndarray) -> np.ndarray:
    """:func:`stochastic_universal` from its draws, for one wheel ``expectation`` (size,) or one a
    row (..., size) with ``first`` (...) and ``shuffle`` (..., n_parents)."""
    wheel = np.cumsum(expectation, axis=-1) / np.sum(expectation, axis=-1, keepdims=True)
    pointers = np.asarray(first)[..., None] + 1.0 / n_parents * np.arange(n_parents)
    before = (wheel[..., None, :] < pointers[..., :, None]).sum(axis=-1)   # searchsorted, side="left"
    return np.take_along_axis(np.minimum(before, wheel.shape[-1] - 1), shuffle, axis=-1)


def scattered_crossover(first: np.ndarray, second: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Each child point is the same-index point of ``first`` or ``second``, by a fair coin."""
    return crossover_from(first, second, rng.random(first.shape[:2]))


def crossover_from(first: np.ndarray, second: np.ndarray, coins: np.ndarray) -> np.ndarray:
    """:func:`scattered_crossover` from its coins (children, points) in [0, 1)."""
    return np.where((coins < 0.5)[..., None], first, second)


def gaussian_mutation(parents: np.ndarray, sigma: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Move points of each parent by N(0, sigma^2) per axis (sigma (2,) px in frame axes).

    Each point moves with probability 1/2, and at least one point of every child moves, so a
    mutant never copies its parent while sigma > 0.
    """
    return mutation_from(parents, sigma, *mutation_draws(parents.shape, rng))


def mutation_draws(shape, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`gaussian_mutation` draws for parents of ``shape`` (count, beta, 2): a coin for
    each point, the point that moves whatever the coins, the normal steps."""
    count, beta = shape[:2]
    return rng.random((count, beta)), rng.integers(0, beta, size=count), rng.normal(size=shape)


def mutation_from(parents: np.ndarray, sigma: np.ndarray, coins: np.ndarray, forced: np.ndarray,
                  normal: np.ndarray) -> np.ndarray:
    """:func:`gaussian_mutation` from its draws; leading axes before (count, beta, 2) are batches,
    with ``sigma`` broadcast to them."""
    moves = coins < 0.5
    np.put_along_axis(moves, forced[..., None], True, axis=-1)
    step = normal * np.asarray(sigma, dtype=np.float64)
    return parents + np.where(moves[..., None], step, 0.0)


def mutation_sigma(frame: Frame, rate: float, generation: int, generations: int) -> np.ndarray:
    """MATLAB ``mutationgaussian`` scale with Shrink = 1: rate * extent * (1 - generation/generations)."""
    return rate * frame.extent * (1.0 - generation / max(generations, 1))


@dataclass(frozen=True)
class Breeding:
    """How a population of ``size`` splits into elites, crossover children and mutants."""

    size: int
    elite: int
    crossover: float

    @property
    def n_crossover(self) -> int:
        return int(round(self.crossover * (self.size - self.elite)))

    @property
    def n_mutation(self) -> int:
        return self.size - self.elite - self.n_crossover

    @property
    def n_parents(self) -> int:
        return 2 * self.n_crossover + self.n_mutation


def next_generation(population: np.ndarray, order: np.ndarray, breeding: Breeding, sigma: np.ndarray,
                    frame: Frame, rng: np.random.Generator) -> np.ndarray:
    """One EA step. ``order``: individuals best first (feasible by length, then infeasible)."""
    ranks = np.empty(len(order), dtype=np.float64)
    ranks[order] = np.arange(1, len(order) + 1)
    parents = stochastic_universal(rank_scaling(ranks, breeding.n_parents), breeding.n_parents, rng)
    n_pairs = breeding.n_crossover
    elites = population[order[:breeding.elite]]
    crossed = scattered_crossover(population[parents[0:2 * n_pairs:2]],
                                  population[parents[1:2 * n_pairs:2]], rng)
    mutants = gaussian_mutation(population[parents[2 * n_pairs:]], sigma, rng)
    children = repair(frame, np.concatenate([crossed, mutants]))
    return np.concatenate([elites, children])
