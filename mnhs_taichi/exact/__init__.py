"""``planner="exact"``: the exact any-angle optimum under SPEC's corner rule, by A* on the
visibility graph of the convex obstacle corners (``corners``)."""

from mnhs_taichi.exact.corners import CornerGraph, ExactPlanner, shortest_path  # noqa: F401
