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
