"""Shared fixtures. Taichi runs on the CPU backend, headless."""

from pathlib import Path

import numpy as np
import pytest

from mnhs_taichi.maps.movingai import tolerance as movingai_tolerance  # noqa: F401  (re-exported)

PROJECT = Path(__file__).resolve().parents[1]
MOVINGAI = PROJECT / "tests" / "data" / "movingai"   # a copy of ../shared/benchmarks/movingai


@pytest.fixture(scope="session")
def taichi_cpu():
    import mnhs_taichi

    return mnhs_taichi.init(arch="cpu")


@pytest.fixture(scope="session")
def movingai() -> Path:
    return MOVINGAI


@pytest.fixture
def block_map(tmp_path) -> Path:
    """``tmp_path / "block.png"``: the command-line tests' quick map (``cli.block_image``)."""
    import cv2
    from cli import block_image

    cv2.imwrite(str(tmp_path / "block.png"), block_image())
    return tmp_path / "block.png"


def exact_optimum(map_name: str, scen_index: int) -> dict:
    """The row of ``exact_optima.json`` (the independent exact any-angle optima under SPEC's corner
    rule) for a Moving AI problem: start, goal, octile and exact lengths."""
    import json

    rows = json.loads((MOVINGAI / "exact_optima.json").read_text())
    return next(r for r in rows if r["map"] == map_name and r["scen_index"] == scen_index)


def reachable_cells(free: np.ndarray, start) -> set:
    """The free cells (x, y) joined to ``start`` through shared edges (SPEC's corner rule): a plain
    breadth-first search, the independent reference of the connectivity checks; empty when
    ``start`` is not free."""
    from collections import deque

    start = tuple(int(v) for v in start)
    height, width = free.shape
    if not free[start[1], start[0]]:
        return set()
    seen, todo = {start}, deque([start])
    while todo:
        x, y = todo.popleft()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < width and 0 <= ny < height and free[ny, nx] and (nx, ny) not in seen:
                seen.add((nx, ny))
                todo.append((nx, ny))
    return seen


def random_grid(rng: np.random.Generator, shape, density: float) -> np.ndarray:
    return rng.random(shape) >= density


def obstacle_gap(shape, centre, size, radius, point):
    """Distance from the robot disc to the obstacle (< 0: overlap); centre, point (..., 2)."""
    offset = np.asarray(point, dtype=float) - centre
    if shape == "disc":
        return np.hypot(offset[..., 0], offset[..., 1]) - size - radius
    d = np.maximum(np.abs(offset) - np.asarray(size) / 2, 0.0)
    return np.hypot(d[..., 0], d[..., 1]) - radius


def corner_search(graph, source, target):
    """The exact corner search's own answer on ``graph`` (a ``CornerGraph``; ``shortest_path`` may
    answer by the grid route instead): ``(vertices, length)``, an empty path and inf where none."""
    from mnhs_taichi.exact.corners import CornerSearch

    search = CornerSearch(graph, source, target)
    path, cost = search.run()
    return (search.points[path] if path else np.zeros((0, 2), dtype=np.int64)), cost
