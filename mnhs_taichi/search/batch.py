"""MNHS on a batch of small graphs at once: the same search as ``core._search``, one numpy
step for every graph of the batch instead of a Python loop per graph.

The leg-wise EA (``legs.py``) scores thousands of graphs of about ten vertices per generation; one
search of ``mnhs_graph`` costs some 60 us in Python, one step here costs about as much for the whole
batch. The rules are those of section III as ``mnhs_core`` implements them: each step neuron 1 takes
the open vertex of lowest ``f = g + h``, neuron k the lowest of band k of ``[fmin, fmax]`` cut into
``alpha`` bands (an empty band is skipped); the taken vertices are closed and expanded in neuron
order, an expansion skipping a vertex an earlier neuron of the step re-opened; a neighbour is
(re-)opened when its ``g`` improves. ``stop="optimal"`` ends a graph's search when neuron 1 takes the
goal, ``"first"`` when any neuron does. Equal ``f`` are broken by vertex number, where ``mnhs_core``
breaks them by the order vertices were opened, so on ties the path may differ; the cost of an
optimal search does not (``tests/test_legs.py`` checks both against ``mnhs_graph``).
"""

from dataclasses import dataclass

import numpy as np

from mnhs_taichi.search.mnhs import _check


@dataclass(frozen=True)
class BatchResult:
    """``cost`` (B,) px, inf where no path; ``parent`` (B, N) the search tree (-1: none);
    ``reached`` (B, N) bool, the vertices with a finite ``g`` when the search ended."""

    cost: np.ndarray
    parent: np.ndarray
    reached: np.ndarray
    source: int
    target: int

    @property
    def found(self) -> np.ndarray:
        return np.isfinite(self.cost)

    def path(self, b: int) -> np.ndarray:
        """Vertex ids of graph ``b``'s path, source first (empty when none was found)."""
        if not self.found[b]:
            return np.zeros(0, dtype=np.int64)
        path = [self.target]
        while path[-1] != self.source:
            path.append(int(self.parent[b, path[-1]]))
        return np.asarray(path[::-1], dtype=np.int64)


def mnhs_batch(weights: np.ndarray, coords: np.ndarray, source: int, target: int, alpha: int = 2,
               stop: str = "optimal") -> BatchResult:
    """MNHS from ``source`` to ``target`` on each graph of ``weights`` (B, N, N) px (inf = no edge),
    with the Euclidean heuristic from ``coords`` (B, N, 2) px."""
    _check(alpha, stop)
    weights = np.asarray(weights, dtype=np.float64)
    count, n = weights.shape[:2]
    coords = np.asarray(coords, dtype=np.float64)
    h = np.hypot(*(coords - coords[:, target:target + 1]).transpose(2, 0, 1))
    g = np.full((count, n), np.inf)
    g[:, source] = 0.0
    parent = np.full((count, n), -1, dtype=np.int64)
    open_ = np.zeros((count, n), dtype=bool)
    open_[:, source] = True
    cost = np.full(count, np.inf)
    live = np.arange(count)
    while len(live):
        f = np.where(open_[live], g[live] + h[live], np.inf)
        first = np.argmin(f, axis=1)
        fmin = f[np.arange(len(live)), first]
        has_open = np.isfinite(fmin)
        live, f, first, fmin = live[has_open], f[has_open], first[has_open], fmin[has_open]
        if not len(live):
            break
        taken = [first]
        if alpha > 1:
            fmax = np.max(np.where(np.isfinite(f), f, -np.inf), axis=1)
            width = (fmax - fmin) / alpha
            for k in range(1, alpha):
                lo = fmin + k * width
                band = (f >= lo[:, None]) & np.isfinite(f)
                if k < alpha - 1:
                    band &= f < (lo + width)[:, None]
                band &= (width > 0)[:, None]
                pick = np.argmin(np.where(band, f, np.inf), axis=1)
                taken.append(np.where(band.any(axis=1), pick, -1))
        taken = np.stack(taken, axis=1)                                   # (L, alpha), -1 = none
        hit = taken == target
        ended = hit[:, 0] | ((stop == "first") & hit.any(axis=1))
        cost[live[ended]] = g[live[ended], target]
        taken[hit] = -1                                                   # the goal waits for neuron 1
        live, taken = live[~ended], taken[~ended]
        rows, cols = np.nonzero(taken >= 0)
        open_[live[rows], taken[rows, cols]] = False
        for k in range(taken.shape[1]):
            mine = taken[:, k] >= 0
            b, node = live[mine], taken[mine, k]
            still = ~open_[b, node]                      # not re-opened by an earlier neuron
            b, node = b[still], node[still]
            g_new = g[b, node][:, None] + weights[b, node]
            better = g_new < g[b]
            rb, nb = np.nonzero(better)
            g[b[rb], nb] = g_new[rb, nb]
            parent[b[rb], nb] = node[rb]
            open_[b[rb], nb] = True
    return BatchResult(cost, parent, np.isfinite(g), source, target)


def gaps(weights: np.ndarray, coords: np.ndarray, found: BatchResult) -> np.ndarray:
    """(B,) px: 0 for a graph with a path; else the shortest distance between the vertices the
    source reaches and those that reach the goal (a smaller gap is closer to a connection)."""
    out = np.zeros(len(weights))
    lost = np.flatnonzero(~found.found)
    if len(lost):
        points = np.asarray(coords, dtype=np.float64)[lost]
        back = mnhs_batch(np.asarray(weights)[lost].transpose(0, 2, 1), points, found.target, found.source, alpha=1)
        # Every lost graph has a pair (its source reaches itself, its goal reaches itself): the
        # distances of the pairs only, each graph's least.
        b, i, j = np.nonzero(found.reached[lost][:, :, None] & back.reached[:, None, :])
        dist = np.hypot(points[b, i, 0] - points[b, j, 0], points[b, i, 1] - points[b, j, 1])
        out[lost] = np.minimum.reduceat(dist, np.searchsorted(b, np.arange(len(lost))))
    return out
