"""mnhs-taichi: robot path planning by an evolutionary algorithm fused with Multi-Neuron Heuristic Search.

Kala, Shukla, Tiwari, "Fusion of Evolutionary Algorithms and Multi-Neuron Heuristic Search for
Robotic Path Planning". Importing the package does not import Taichi: it starts lazily on the CPU
at the first kernel call, or on the backend given to :func:`init`.
"""

from mnhs_taichi.grid import EndpointError, inflate
from mnhs_taichi.maps import GridMap, MapError, load_map
from mnhs_taichi.runtime import BackendError, init

__all__ = [
    "BackendError", "EndpointError", "GridMap", "MapError", "PlanResult", "PlanStatus", "PlannerConfig",
    "inflate", "init", "load_map", "plan",
]


def __getattr__(name):
    # The planner pulls in the EA and MNHS; keep `import mnhs_taichi` light for the command line.
    if name in ("plan", "PlannerConfig", "PlanResult", "PlanStatus"):
        from mnhs_taichi import planner

        return getattr(planner, name)
    raise AttributeError(f"module 'mnhs_taichi' has no attribute {name!r}")
