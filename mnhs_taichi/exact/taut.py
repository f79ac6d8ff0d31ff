"""The exact optimum without a search, where the free space has no holes.

Where the free cells enclose no obstacle, every path between two points can be deformed into every
other, and a path that is *taut* (it bends only at convex obstacle corners, and at each it turns
round the corner's obstacle cell, tangent to it on both sides) is the unique shortest one: a
simply connected planar region with its length metric is CAT(0) (Bishop, "The intrinsic geometry of
a Jordan domain", 2008), and there a locally shortest path is the shortest.

So a path that is nearly taut already (the engine's refined path, whose bends sit a fraction of a px
off their corners) gives the optimum at once: snap its bends to their corners, pull the string
(each kept point to the farthest later one it sees, by the exact integer rule), and check the
result is taut. When any step fails (a hole, a bend off a corner, a turn the wrong way) the answer
is None and the caller searches as before (``corners.shortest_path``). The taut test is the one the
corner search prunes with (``kernels/corners.py``): where it holds, the search's answer is this
path, the same vertices and the same length.
"""

import numpy as np

from mnhs_taichi.exact.bounds import polyline_length

SNAP = 0.3   # px: a bend this close to a convex corner (each way) is taken to bend at it


def pull(kernel, graph, points: np.ndarray, window: int = 8) -> np.ndarray | None:
    """The doubled ``points`` (K, 2) pulled greedily: from each kept point the farthest later point
    it sees of those it asked. Each point asks its next ``window`` in one launch for all; a point that
    sees all it asked asks as many again beyond them. None where a kept point sees none of them (the
    result need not be taut: :func:`is_taut` decides)."""
    k = len(points)
    farthest = np.zeros(k, dtype=np.int64)   # the farthest offset each point sees, 0: none
    asked = np.zeros(k, dtype=np.int64)      # how many offsets each point has asked
    rows = np.arange(k - 1)
    while len(rows):
        start = asked[rows]
        count = np.minimum(np.maximum(start, window), k - 1 - rows - start)
        a = np.repeat(rows, count)
        offset = np.arange(len(a)) - np.repeat(np.cumsum(count) - count, count) + np.repeat(start, count) + 1
        seen = kernel.sight(graph.grid, graph.clearance, points[a], points[a + offset])
        np.maximum.at(farthest, a[seen], offset[seen])
        asked[rows] += count
        rows = rows[(farthest[rows] == asked[rows]) & (rows + asked[rows] < k - 1)]
    kept, anchor = [0], 0
    while anchor < k - 1:
        if farthest[anchor] == 0:
            return None
        anchor += int(farthest[anchor])
        kept.append(anchor)
    return points[kept]


def is_taut(graph, vertices: np.ndarray) -> bool:
    """True if every inner vertex of the doubled polyline is a convex corner where the path turns
    strictly round the corner's obstacle cell and both segments are tangent to it there."""
    inner = vertices[1:-1]
    if not len(inner):
        return True
    if (inner % 2 != 0).any():
        return False
    quad = graph.lookup[inner[:, 1] // 2, inner[:, 0] // 2]
    arrive, leave = inner - vertices[:-2], vertices[2:] - inner
    sx, sy = quad[:, 0], quad[:, 1]
    side = arrive[:, 0] * sy - arrive[:, 1] * sx
    turn = (arrive[:, 0] * leave[:, 1] - arrive[:, 1] * leave[:, 0]) * side
    tangent = ((arrive[:, 0] * arrive[:, 1] * sx * sy <= 0) & (leave[:, 0] * leave[:, 1] * sx * sy <= 0))
    return bool(((sx != 0) & tangent & (turn > 0)).all())


def candidates(graph, path: np.ndarray) -> np.ndarray:
    """The doubled points (K, 2) int64 the pull starts from: the ends of ``path`` (K, 2) px, and for
    each bend its nearest lattice point where that is a convex corner at most ``SNAP`` px away each
    way (refinement leaves its bends that close), else its nearest point of the half-px lattice (a
    step for the pull, which a taut path cannot keep)."""
    ends = graph.doubled(path[[0, -1]])
    near = np.rint(path[1:-1])
    corners = 2 * (near.astype(np.int64) + 1)
    convex = ((graph.lookup[corners[:, 1] // 2, corners[:, 0] // 2] != 0).any(axis=1)
              & (np.abs(path[1:-1] - near).max(axis=1) <= SNAP))
    inner = np.where(convex[:, None], corners, graph.doubled(path[1:-1]))
    points = np.concatenate([ends[:1], inner, ends[1:]])
    points = points[np.concatenate([[True], (np.diff(points, axis=0) != 0).any(axis=1)])]
    return points


def taut_optimum(graph, path: np.ndarray):
    """``(vertices (K, 2) int64 doubled, length px)``: the shortest path on ``graph``
    (``corners.CornerGraph``) between the ends of ``path`` (K, 2) px, both cell centres or lattice
    points, found by pulling ``path`` taut; None where the region has holes or the pulled path is not
    taut (then only a search can tell)."""
    from kernels import corners as kernel

    if not graph.simply_connected:
        return None
    path = np.asarray(path, dtype=np.float64)
    points = candidates(graph, path)
    vertices = pull(kernel, graph, points) if len(points) > 1 else None
    if vertices is None or not is_taut(graph, vertices):
        return None
    return vertices, polyline_length(vertices)
