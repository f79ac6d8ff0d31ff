"""What the planners hand out: the start of a run, one snapshot per generation, search steps, the result.

Observers (the recorder, a progress bar, a test) receive these and never reach into a planner. An
observer implements any subset of :class:`Observer`'s methods; :class:`Observers` fans one
notification out to several.
"""

import enum
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mnhs_taichi.config import PlannerConfig

if TYPE_CHECKING:
    from mnhs_taichi.problem import Problem


class PlanStatus(enum.Enum):
    FOUND = "found"
    NO_PATH = "no path"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class GenerationRecord:
    """One generation of the history: lengths px (nan when none is feasible), times s.

    ``t_kernel``: line of sight; ``t_mnhs``: MNHS on every graph; ``t_ea``: breeding the next one.
    """

    generation: int
    best: float
    mean: float
    feasible_share: float
    t_kernel: float
    t_mnhs: float
    t_ea: float


@dataclass(frozen=True)
class RunStart:
    """What the observers get before the first generation: the :class:`~mnhs_taichi.problem.Problem`,
    the config, the run's integer ``seed`` (None when a Generator was handed in), and what will run:
    the effective ``beta``, the ``generations`` and the ``individuals`` of each graph's population
    (per leg for the leg-wise EA); all 0 for the planners that answer in one search."""

    problem: "Problem"
    config: PlannerConfig
    seed: int | None
    beta: int
    generations: int = 0
    individuals: int = 0


@dataclass(frozen=True)
class Snapshot:
    """One generation as the observers see it. Points px (x, y); ``best_*`` from the best individual."""

    generation: int
    waypoints: np.ndarray        # (P, beta, 2) every waypoint of every individual
    best_waypoints: np.ndarray   # (beta, 2)
    best_edges: np.ndarray       # (E, 2, 2) the best individual's free edges
    best_path: np.ndarray        # (K, 2), empty when no individual is feasible
    record: GenerationRecord

    @classmethod
    def of(cls, record: GenerationRecord, points: np.ndarray, weights: np.ndarray, path, best: int) -> "Snapshot":
        """From a generation's graph points (P, N, 2), the best individual's edge weights (N, N, inf =
        no edge) and its path (K, 2) px or None."""
        own = points[best].astype(np.float64)
        i, j = np.nonzero(np.triu(np.isfinite(weights), 1))
        return cls(generation=record.generation, waypoints=points[:, 1:-1].copy(), best_waypoints=own[1:-1],
                   best_edges=np.stack([own[i], own[j]], axis=1),
                   best_path=np.zeros((0, 2)) if path is None else path, record=record)


@dataclass(frozen=True)
class SearchFrame:
    """A batch of grid-search expansions from step ``step`` on: ``cells[k]`` (K, 2) int (x, y) are the
    cells neuron k + 1 expanded in it."""

    step: int
    cells: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class PlanResult:
    """``path`` (K, 2) float64 px from the source point to the goal centre; ``length`` px.

    ``ea_length``: the EA's own best path before refinement (nan when it had none);
    ``expanded``: cells the grid planner expanded (0 for the EA); ``notes``: what the planner did
    beyond the paper (a grown beta, legs, a fallback), one line each. ``legs``: the leg-wise EA's
    individuals per leg when it held the route (``legs.py``), else 0.
    """

    path: np.ndarray
    length: float
    feasible: bool
    status: PlanStatus
    history: list[GenerationRecord]
    start: tuple[int, int]
    goal: tuple[int, int]
    beta: int
    timings: dict[str, float]
    seed: int | None
    config: PlannerConfig
    ea_length: float = math.nan
    expanded: int = 0
    notes: list[str] = field(default_factory=list)
    legs: int = 0

    def to_world(self, resolution: float, origin, height: int) -> np.ndarray:
        """``path`` in metres in a ROS map frame: ``resolution`` m/px, ``origin`` (x, y) m of the image's
        lower-left corner, an image ``height`` px tall (``frames.py``)."""
        from mnhs_taichi.maps.frames import px_to_world

        return px_to_world(self.path, resolution, origin, height)

    def to_png(self, path, m):
        """A picture of this result (``output/picture.py``) on map ``m``, the GridMap or bool array it
        was planned on, written to ``path`` (.png); returns the path."""
        from mnhs_taichi.output.picture import plan_picture, write_png
        from mnhs_taichi.problem import Problem

        return write_png(path, plan_picture(Problem.build(m, self.config.radius, self.start, self.goal), self.path))


class Observer(Protocol):
    """What a planner calls; every method is optional."""

    def on_start(self, start: RunStart) -> None: ...
    def on_stage(self, stage: str, running: bool) -> None: ...   # "seed", "search", "refine"...
    def on_generation(self, snapshot: Snapshot) -> None: ...
    def on_search_step(self, frame: SearchFrame) -> None: ...
    def on_finish(self, result: PlanResult) -> None: ...


def listens(observer, method: str) -> bool:
    return observer is not None and callable(getattr(observer, method, None))


def notify(observer, method: str, *args) -> None:
    """Call ``observer.method(*args)`` when the observer has that method."""
    if listens(observer, method):
        getattr(observer, method)(*args)


class Observers:
    """Fan one planner notification out to several observers (None entries are dropped)."""

    def __init__(self, *observers):
        self.observers = [o for o in observers if o is not None]

    def __getattr__(self, name):
        handlers = [getattr(o, name) for o in self.observers if listens(o, name)]
        if not handlers:
            raise AttributeError(name)

        def fan_out(*args):
            for handler in handlers:
                handler(*args)

        return fan_out
