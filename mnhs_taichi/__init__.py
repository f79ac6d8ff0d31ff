"""mnhs-taichi: robot path planning by an evolutionary algorithm fused with Multi-Neuron Heuristic Search.

Kala, Shukla, Tiwari, "Fusion of Evolutionary Algorithms and Multi-Neuron Heuristic Search for
Robotic Path Planning". Importing the package does not import Taichi: it starts lazily on the CPU
at the first kernel call, or on the backend given to :func:`init`.
"""

from mnhs_taichi.config import ConfigError, PlannerConfig
from mnhs_taichi.errors import EndpointError, MapError
from mnhs_taichi.events import GenerationRecord, Observers, PlanResult, PlanStatus, RunStart, Snapshot
from mnhs_taichi.maps.grid import inflate
from mnhs_taichi.maps import GridMap, example, load_map
from mnhs_taichi.runtime import BackendError, init
from mnhs_taichi.problem import Problem
from mnhs_taichi.sight import ReferenceSight

__all__ = [
    "BackendError", "ConfigError", "EndpointError", "GenerationRecord", "GridMap", "MapError", "Observers",
    "PlanResult", "PlanStatus", "Planner", "PlannerConfig", "Problem", "ReferenceSight", "RunStart", "Snapshot", "example",
    "inflate", "init", "load_map", "make_planner", "plan",
]


def __getattr__(name):
    # The engine pulls in the EA and MNHS; keep `import mnhs_taichi` light for the command line.
    if name == "Planner":
        from mnhs_taichi.engine.planner import Planner

        return Planner
    if name in ("plan", "make_planner"):
        from mnhs_taichi import planners

        return getattr(planners, name)
    raise AttributeError(f"module 'mnhs_taichi' has no attribute {name!r}")
