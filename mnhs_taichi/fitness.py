"""Fitness (section IV-B): decode each individual to its graph, score it by MNHS.

Decoding adds the source and the goal to an individual's ``beta`` waypoints. The line-of-sight
backend says which of the graph's edges are free; their weights are then the segments' float64
lengths, so every backend that gives the same visibility gives the same fitness to the last bit.

Fitness of an individual with no source-goal path: it ranks below every feasible one, and among
the infeasible, by the *gap* between the vertices reachable from the source and those that reach
the goal (the shortest distance between the two sets, px): a smaller gap is closer to a connection.
"""

import numpy as np

from mnhs_taichi import ea
from mnhs_taichi.mnhs import mnhs_graph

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
    exact = points.astype(np.float64)
    lengths = np.hypot(*(exact[:, None, :, :] - exact[:, :, None, :]).transpose(3, 0, 1, 2))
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
        # On one map the graph is a function of the points, so they are an exact (and small) key.
        key = points.tobytes()
        hit = self.memo.get(key)
        if hit is None:
            goal = len(weights) - 1
            found = mnhs_graph(weights, points, 0, goal, alpha=self.alpha, stop=self.stop)
            gap = 0.0
            if not found.found:
                back = mnhs_graph(weights.T, points, goal, 0, alpha=self.alpha, stop=self.stop)
                near, far = points[found.order].astype(np.float64), points[back.order].astype(np.float64)
                gap = float(np.min(np.hypot(*(near[:, None] - far[None]).transpose(2, 0, 1))))
            hit = (found.cost, found.path, gap)
            if len(self.memo) > _MEMO_LIMIT:
                self.memo.clear()
            self.memo[key] = hit
        return hit

    def population(self, weights: np.ndarray, points: np.ndarray):
        """Every individual: lengths (P,) px (inf if infeasible), vertex paths, gaps (P,) px."""
        count = len(points)
        lengths, gaps = np.full(count, np.inf), np.zeros(count)
        paths = []
        for p in range(count):
            lengths[p], path, gaps[p] = self(weights[p], points[p])
            paths.append(path)
        return lengths, paths, gaps


def ranking(lengths: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """Individuals best first: feasible by length, then infeasible by gap."""
    feasible = np.isfinite(lengths)
    return np.lexsort((np.where(feasible, lengths, gaps), ~feasible))
