"""Seeding the EA from a coarse-grid MNHS path: how the planner solves mazes and switchbacks.

Five random points almost never connect start and goal through a maze, and the paper's EA has
nothing to climb while no individual is feasible. So before the EA starts, grid MNHS (the same
search as on an individual's graph) runs on a coarse copy of the map: a coarse cell of ``k x k`` px
is free only when all its pixels are, so every coarse move is a free segment on the real map. The
coarse path is then string-pulled (``refine.shortcut``: each waypoint joined to the farthest later
one in line of sight), which leaves the few waypoints where the route turns. Those seed part of the population,
and when they are more than ``beta``, ``beta`` grows to fit them. The EA and MNHS then optimise as
usual; the random individuals still compete.

``k`` is chosen so the coarse grid has at most ``COARSE_CELLS`` cells on its long side, and halves
down to 1 (the map itself) when the coarse grid closes a narrow corridor.
"""

from dataclasses import dataclass

import numpy as np

from mnhs_taichi.mnhs import mnhs_grid
from mnhs_taichi.refine import shortcut
from mnhs_taichi.visibility import LineOfSight

COARSE_CELLS = 192
_PULL_WINDOW = 512
_ENDPOINT_CANDIDATES = 64


@dataclass(frozen=True)
class SeedPath:
    """A free polyline from start to goal (``points`` (K, 2) px) and the interior ``waypoints``."""

    points: np.ndarray
    factor: int
    expanded: int

    @property
    def waypoints(self) -> np.ndarray:
        return self.points[1:-1]


def coarse_grid(free: np.ndarray, factor: int) -> np.ndarray:
    """(ceil(H/k), ceil(W/k)) bool: a coarse cell is free when all its k x k pixels are."""
    height, width = free.shape
    rows, cols = -(-height // factor), -(-width // factor)
    padded = np.zeros((rows * factor, cols * factor), dtype=bool)
    padded[:height, :width] = free
    return padded.reshape(rows, factor, cols, factor).all(axis=(1, 3))


def _attach(sight: LineOfSight, coarse: np.ndarray, factor: int, point: np.ndarray) -> tuple[int, int] | None:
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


def seed_path(sight: LineOfSight, start: np.ndarray, goal: np.ndarray, alpha: int = 1) -> SeedPath | None:
    """A string-pulled free path start -> goal (px) on ``sight.free``, or None when the goal is unreachable.

    One neuron by default (A*): the seed needs only a route, and every extra neuron multiplies the
    cells a grid search expands (``benchmarks/mnhs.py`` measures by how much)."""
    free = sight.free
    factor = max(1, int(np.ceil(max(free.shape) / COARSE_CELLS)))
    expanded = 0
    while True:
        coarse = coarse_grid(free, factor)
        ends = [_attach(sight, coarse, factor, p) for p in (start, goal)]
        if None not in ends:
            found = mnhs_grid(coarse, ends[0], ends[1], alpha=alpha, connectivity=8)
            expanded += found.expanded
            if found.found:
                centres = (found.path.astype(np.float64) + 0.5) * factor
                polyline = np.concatenate([start[None], centres, goal[None]])
                return SeedPath(shortcut(sight, polyline, lookahead=_PULL_WINDOW), factor, expanded)
        if factor == 1:
            return None
        factor //= 2
