"""Fitness (``engine/fitness.py``): edge weights, MNHS scores and the ranking, against Dijkstra."""

import heapq
import math

import numpy as np

from mnhs_taichi.engine.fitness import Scorer, edge_weights, ranking


def dijkstra(weights: np.ndarray, source: int, target: int) -> float:
    best, todo = {source: 0.0}, [(0.0, source)]
    while todo:
        d, node = heapq.heappop(todo)
        if node == target:
            return d
        if d > best[node]:
            continue
        for nb in range(len(weights)):
            w = weights[node, nb]
            if nb != node and math.isfinite(w) and d + w < best.get(nb, math.inf):
                best[nb] = d + w
                heapq.heappush(todo, (d + w, nb))
    return math.inf


def test_edge_weights_are_float64_lengths_where_the_kernel_saw_a_free_segment():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 100, size=(3, 6, 2)).astype(np.float32)
    visibility = np.where(rng.random((3, 6, 6)) < 0.5, np.inf, 1.0).astype(np.float32)
    weights = edge_weights(visibility, points, monotone=False)
    exact = points.astype(np.float64)
    for p, i, j in np.ndindex(3, 6, 6):
        expected = math.hypot(*(exact[p, i] - exact[p, j])) if math.isfinite(visibility[p, i, j]) else math.inf
        assert weights[p, i, j] == expected
    forward = edge_weights(visibility, points, monotone=True)
    assert np.all(np.isinf(np.tril(forward[0], -1)[np.tril_indices(6, -1)]))
    assert np.array_equal(np.triu(forward, 1), np.triu(weights, 1))


def test_scores_are_shortest_paths_and_infeasible_ones_rank_by_gap():
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 50, size=(40, 7, 2))
    exact = points.astype(np.float64)
    lengths = np.hypot(*(exact[:, :, None] - exact[:, None]).transpose(3, 0, 1, 2))
    blocked = np.triu(rng.random((40, 7, 7)) < 0.8, 1)
    weights = np.where(blocked | blocked.transpose(0, 2, 1), np.inf, lengths)   # undirected
    found, paths, gaps = Scorer(alpha=2, stop="optimal").population(weights, points)
    feasible = 0
    for p in range(40):
        assert found[p] == dijkstra(weights[p], 0, 6)
        if math.isfinite(found[p]):
            feasible += 1
            assert gaps[p] == 0 and paths[p][0] == 0 and paths[p][-1] == 6
        else:
            assert gaps[p] > 0
    assert 5 <= feasible <= 35
    order = ranking(found, gaps)
    ranked = found[order]
    first_infeasible = int(np.argmax(~np.isfinite(ranked))) if not np.isfinite(ranked).all() else len(ranked)
    assert np.all(np.diff(ranked[:first_infeasible]) >= 0) and not np.isfinite(ranked[first_infeasible:]).any()
    assert np.all(np.diff(gaps[order][first_infeasible:]) >= 0)
