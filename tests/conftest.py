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


def random_grid(rng: np.random.Generator, shape, density: float) -> np.ndarray:
    return rng.random(shape) >= density


def obstacle_gap(shape, centre, size, radius, point):
    """Distance from the robot disc to the obstacle (< 0: overlap); centre, point (..., 2)."""
    offset = np.asarray(point, dtype=float) - centre
    if shape == "disc":
        return np.hypot(offset[..., 0], offset[..., 1]) - size - radius
    d = np.maximum(np.abs(offset) - np.asarray(size) / 2, 0.0)
    return np.hypot(d[..., 0], d[..., 1]) - radius
