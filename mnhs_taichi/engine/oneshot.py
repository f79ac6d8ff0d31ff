"""``planner="mnhs"``: grid MNHS alone, the paper's section III on the map itself (8-connected).

The search's expansions go to the observers as :class:`~mnhs_taichi.events.SearchFrame` events (at
most ``MAX_SEARCH_FRAMES`` batches), only when an observer listens for them; recording them never
changes the search.
"""

import math
import time

import numpy as np

from mnhs_taichi.config import PlannerConfig
from mnhs_taichi.events import PlanResult, PlanStatus, RunStart, SearchFrame, listens, notify
from mnhs_taichi.geometry import path_length
from mnhs_taichi.maps.grid import NOT_CONNECTED, cell_centre
from mnhs_taichi.problem import Problem
from mnhs_taichi.search.mnhs import SearchInterrupted, mnhs_grid

MAX_SEARCH_FRAMES = 400


class SearchPlanner:
    """A planner that answers in one search (the grid's here, the exact one in ``exact/corners.py``): the
    problem checked at construction, then :meth:`run`, which tells the observers, searches with
    :meth:`_search`, validates the path in float64 and reports it."""

    def __init__(self, m, start=None, goal=None, config: PlannerConfig = PlannerConfig(),  # noqa: B008
                 seed=0, observer=None):
        self.problem = m if isinstance(m, Problem) else Problem.build(m, config.radius, start, goal)
        self.map = self.problem.map
        self.config, self.seed, self.observer = config, seed, observer
        self.free, self.start, self.goal = self.problem.grown, self.problem.start, self.problem.goal

    @property
    def reachable(self) -> bool:
        """Are the start and goal connected at all (then the search runs)?"""
        return self.problem.reachable

    def _search(self, should_stop) -> tuple[np.ndarray, int, str | None]:
        """``(path px, expanded, note)`` of one search; raises SearchInterrupted."""
        raise NotImplementedError

    def _joined(self, path: np.ndarray) -> tuple[np.ndarray, str | None]:
        """``path`` (between the start and goal cells' centres) from the problem's own ``source`` and
        to its ``target`` where those lie off the centres (a robot's position, a point in metres):
        each joined by a segment inside its own cell, checked with the rest by ``accepts``."""
        if len(path) == 0:
            return path, None
        source, target = self.problem.source, self.problem.target
        head = [] if np.array_equal(source, path[0]) else [source]
        tail = [] if np.array_equal(target, path[-1]) else [target]
        if not head and not tail:
            return path, None
        return (np.vstack([*head, path, *tail]), f"the {self.config.planner} planner searched between cell "
                "centres; its path is joined to the endpoints off them")

    def run(self, should_stop=None) -> PlanResult:
        """Search once; ``should_stop`` is polled during the search (status INTERRUPTED)."""
        config, observer = self.config, self.observer
        t_begin = time.perf_counter()
        notify(observer, "on_start", RunStart(self.problem, config, self.seed, 0))
        status, notes, path, expanded = PlanStatus.NO_PATH, [], np.zeros((0, 2)), 0
        if not self.reachable:
            notes.append(NOT_CONNECTED)
        else:
            notify(observer, "on_stage", "search", True)
            try:
                path, expanded, note = self._search(should_stop)
                notes.extend([note] if note else [])
                path, joined = self._joined(path)
                notes.extend([joined] if joined else [])
            except SearchInterrupted:
                status = PlanStatus.INTERRUPTED
            notify(observer, "on_stage", "search", False)
        timings = {self.STAGE: time.perf_counter() - t_begin}
        t0 = time.perf_counter()
        valid = len(path) > 0 and self.problem.accepts(path)
        timings["validate"] = time.perf_counter() - t0
        if valid:
            status = PlanStatus.FOUND
        elif len(path):
            notes.append(f"the {config.planner} path failed the float64 check (a bug: please report it)")
        timings["total"] = time.perf_counter() - t_begin
        result = PlanResult(
            path=path if valid else np.zeros((0, 2)), length=path_length(path) if valid else math.inf,
            feasible=valid, status=status, history=[], start=self.start, goal=self.goal, beta=0,
            timings=timings, seed=self.seed, config=config, expanded=expanded, notes=notes)
        notify(observer, "on_finish", result)
        return result


class GridPlanner(SearchPlanner):
    """Grid MNHS from cell ``start`` to ``goal`` on ``m`` with ``config.alpha`` neurons and
    ``config.stop``; the path runs through cell centres. Construction checks the problem."""

    STAGE = "mnhs"

    def _search(self, should_stop):
        config, observer = self.config, self.observer
        found = mnhs_grid(self.free, self.start, self.goal, alpha=config.alpha, connectivity=8, stop=config.stop,
                          record=listens(observer, "on_search_step"), interrupt=should_stop)
        if found.trace is not None:
            for frame in search_frames(found.trace):
                notify(observer, "on_search_step", frame)
        return (cell_centre(found.path) if found.found else np.zeros((0, 2))), found.expanded, None


def search_frames(trace: np.ndarray, limit: int = MAX_SEARCH_FRAMES):
    """The expansions ``trace`` (step, neuron, x, y) grouped into at most ``limit`` frames."""
    if len(trace) == 0:
        return
    steps = trace[:, 0]
    neurons = int(trace[:, 1].max()) + 1
    edges = np.unique(np.linspace(0, steps.max() + 1, min(limit, steps.max() + 1) + 1).astype(int))
    batch = np.searchsorted(edges, steps, side="right") - 1
    for frame in range(len(edges) - 1):
        rows = trace[batch == frame]
        yield SearchFrame(int(edges[frame]), tuple(rows[rows[:, 1] == k][:, 2:] for k in range(neurons)))
