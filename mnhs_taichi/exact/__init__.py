"""``planner="exact"``: the exact any-angle optimum under SPEC's corner rule, by A* on the
visibility graph of the convex obstacle corners: expanded lazily (``corners``), or built once for
many queries on one map (``visibility.prepare``)."""

from mnhs_taichi.exact.corners import CornerGraph, ExactPlanner, shortest_path  # noqa: F401
from mnhs_taichi.exact.visibility import VisibilityGraph, prepare  # noqa: F401
