"""Shared fixtures. Taichi runs on the CPU backend, headless."""

from pathlib import Path

import numpy as np
import pytest

PROJECT = Path(__file__).resolve().parents[1]
MOVINGAI = PROJECT.parent / "shared" / "benchmarks" / "movingai"


@pytest.fixture(scope="session")
def taichi_cpu():
    import mnhs_taichi

    return mnhs_taichi.init(arch="cpu")


@pytest.fixture(scope="session")
def movingai() -> Path:
    assert MOVINGAI.is_dir(), f"the Moving AI benchmark files are expected at {MOVINGAI}"
    return MOVINGAI


def read_scenarios(path: Path) -> list[dict]:
    """The problems of a Moving AI .scen file (old and new versions)."""
    rows = []
    for line in path.read_text().splitlines()[1:]:
        parts = line.split("\t")
        if len(parts) < 9:
            continue
        rows.append({"start": (int(parts[4]), int(parts[5])), "goal": (int(parts[6]), int(parts[7])),
                     "optimal": float(parts[8]), "bucket": int(parts[0])})
    return rows


def movingai_tolerance(optimal: float) -> float:
    """The published lengths carry 6 significant digits in the older files (their README)."""
    return max(1e-3, 6e-6 * optimal)


def random_grid(rng: np.random.Generator, shape, density: float) -> np.ndarray:
    return rng.random(shape) >= density
