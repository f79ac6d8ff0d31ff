"""Fitness (section IV-B): decode each individual to its graph, score it by MNHS.

Decoding adds the source and the goal to an individual's ``beta`` waypoints. The line-of-sight
backend says which of the graph's edges are free; their weights are then the segments' float64
lengths, so every backend that gives the same visibility gives the same fitness to the last bit.

Fitness of an individual with no source-goal path: it ranks below every feasible one, and among
the infeasible, by the *gap* between the vertices reachable from the source and those that reach
the goal (the shortest distance between the two sets, px): a smaller gap is closer to a connection.
"""

import numpy as np

from mnhs_taichi.engine import ea
from mnhs_taichi.search.batch import gaps, mnhs_batch

_MEMO_LIMIT = 20_000


def graph_points(population: np.ndarray, frame: ea.Frame, source, target) -> np.ndarray:
    """(P, beta + 2, 2) float32 map points px: source, the decoded waypoints, goal."""
    count = len(population)
    first = np.broadcast_to(np.asarray(source, np.float64), (count, 1, 2))
    last = np.broadcast_to(np.asarray(target, np.float64), (count, 1, 2))
    return np.concatenate([first, frame.to_map(population), last], axis=1).astype(np.float32)


def edge_weights(visibility: np.ndarray, points: np.ndarray, monotone: bool) -> np.ndarray:
    """(P, N, N) float64: the length of each free edge, inf where blocked (or backward when
    ``monotone``: only edges i -> j with i < j in the sorted order)."""
    x, y = points[..., 0].astype(np.float64), points[..., 1].astype(np.float64)
    lengths = np.hypot(x[:, None, :] - x[:, :, None], y[:, None, :] - y[:, :, None])
    weights = np.where(np.isfinite(visibility), lengths, np.inf)
    if monotone:
        weights = np.where(np.triu(np.ones(weights.shape[1:], dtype=bool)), weights, np.inf)
    return weights


class Scorer:
    """MNHS on each individual's graph: (length, vertex path, gap), remembered by the points.

    A failed search has discovered exactly the vertices reachable from the source; one more search
    on the reversed graph finds those that reach the goal. The gap is the shortest distance between
    the two sets (px), 0 when the individual is feasible. Call :meth:`forget` when the map changes:
    the memo assumes one map.
    """

    def __init__(self, alpha: int, stop: str):
        self.alpha, self.stop = alpha, stop
        self.memo: dict[bytes, tuple[float, np.ndarray, float]] = {}

    def forget(self) -> None:
        self.memo.clear()

    def __call__(self, weights: np.ndarray, points: np.ndarray) -> tuple[float, np.ndarray, float]:
        """One graph (N, N) with its points (N, 2): (length, vertex path, gap)."""
        lengths, paths, gaps_out = self.population(weights[None], points[None])
        return float(lengths[0]), paths[0], float(gaps_out[0])

    def population(self, weights: np.ndarray, points: np.ndarray):
        """Every individual: lengths (P,) px (inf if infeasible), vertex paths, gaps (P,) px. The
        graphs not in the memo are searched together (``mnhs_batch``: the same search, one numpy
        step for all of them)."""
        count = len(points)
        keys = [points[p].tobytes() for p in range(count)]
        if len(self.memo) + count > _MEMO_LIMIT:
            self.memo.clear()
        missing = list({key: p for p, key in reversed(list(enumerate(keys))) if key not in self.memo}.values())
        if missing:
            found = mnhs_batch(weights[missing], points[missing], 0, weights.shape[1] - 1, self.alpha, self.stop)
            gap = gaps(weights[missing], points[missing], found)
            for k, p in enumerate(missing):
                self.memo[keys[p]] = (float(found.cost[k]), found.path(k), float(gap[k]))
        lengths, gaps_out = np.full(count, np.inf), np.zeros(count)
        paths = []
        for p, key in enumerate(keys):
            lengths[p], path, gaps_out[p] = self.memo[key]
            paths.append(path)
        return lengths, paths, gaps_out


def ranking(lengths: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """Individuals best first: feasible by length, then infeasible by gap."""
    feasible = np.isfinite(lengths)
    return np.lexsort((np.where(feasible, lengths, gaps), ~feasible))
