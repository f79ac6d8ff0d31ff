"""The example maps of maps/generate.py, made in memory for tests (the generator is the source)."""

import importlib.util

import numpy as np
from conftest import PROJECT

_spec = importlib.util.spec_from_file_location("maps_generate", PROJECT / "maps" / "generate.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)


def paper_map(name: str) -> np.ndarray:
    """(H, W) bool free grid of one of the generator's maps."""
    return generate.all_maps()[name] >= 128
