"""SPEC's public path of the two MNHS front ends: ``from mnhs_taichi.mnhs import mnhs_graph, mnhs_grid``.
They live in :mod:`mnhs_taichi.search.mnhs`."""

from mnhs_taichi.search.mnhs import (  # noqa: F401
    HEURISTICS, STOPS, SearchInterrupted, SearchResult, SearchStatus, mnhs_graph, mnhs_grid,
)
