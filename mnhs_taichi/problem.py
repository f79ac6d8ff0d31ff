"""The planning problem, built once per map and robot radius, and the one path validator.

A :class:`Problem` holds what every planner, re-planner, the app and the recorder need of one
problem: the map as given (``free``), the same grown by the robot ``radius`` (``grown``, what the
planners plan on), the start and goal cells and the points planned between, whether they are
connected at all, and the clearance field of ``grown`` (made on first use). :meth:`Problem.accepts`
is the exact float64 check a path must pass before it is reported: line of sight on ``grown`` and,
with a radius, that clearance from every obstacle square of ``free``.

A simulator that redraws only what moves hands its grids in with :meth:`Problem.regridded`, a robot
that moves with :meth:`Problem.moved`: nothing is grown or measured twice.
"""

import functools
from dataclasses import dataclass, replace

import numpy as np

from mnhs_taichi.errors import EndpointError
from mnhs_taichi.geometry import keeps_clearance, validate_path
from mnhs_taichi.maps import GridMap
from mnhs_taichi.maps.grid import as_grid_map, cell_centre, clearance, connected, inflate, problem_grid


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem. Grids (H, W) bool, True = traversable; points (x, y) float64 px.

    ``map``: the map as loaded (its name, unknown cells and scale); ``free``: the grid planned
    around (the map's own, or one with moving obstacles drawn in); ``grown``: ``free`` with the
    obstacles grown by ``radius`` px; ``start``, ``goal``: cells (x, y); ``source``, ``target``: the
    points planned between (cell centres, or the robot's own position once it moved);
    ``reachable`` (made on first use): start and goal are connected on ``grown``.
    """

    map: GridMap
    radius: float
    free: np.ndarray
    grown: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    source: np.ndarray
    target: np.ndarray
    clearance_field: np.ndarray | None = None

    @classmethod
    def build(cls, m, radius: float = 0.0, start=None, goal=None) -> "Problem":
        """The problem on ``m`` (a GridMap or (H, W) bool array) for a robot of ``radius`` px from
        cell ``start`` to cell ``goal`` ((x, y) ints; None = SPEC's defaults). Raises
        :class:`EndpointError` for an endpoint off the map or not free with the radius."""
        grid_map = as_grid_map(m)
        grown, start, goal = problem_grid(grid_map.free, radius, start, goal, unknown=grid_map.unknown)
        return cls(map=grid_map, radius=float(radius), free=grid_map.free, grown=grown, start=start, goal=goal,
                   source=cell_centre(start), target=cell_centre(goal))

    @functools.cached_property
    def reachable(self) -> bool:
        """Can a point robot get from ``start`` to ``goal`` on ``grown`` at all (``grid.connected``)?"""
        return connected(self.grown, self.start, self.goal)

    @functools.cached_property
    def clearance(self) -> np.ndarray:
        """(H, W) float32: each cell centre's distance to the nearest blocked cell of ``grown`` (or
        the lower bound a simulator handed in), for the line-of-sight walk to skip open space."""
        return clearance(self.grown) if self.clearance_field is None else self.clearance_field

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    def accepts(self, path: np.ndarray) -> bool:
        """The exact float64 check of a path (K, 2) px to report: line of sight on ``grown`` and, with a
        robot radius, that clearance from every obstacle square of ``free``."""
        return validate_path(self.grown, path) and keeps_clearance(self.free, path, self.radius)

    def regridded(self, free: np.ndarray, grown: np.ndarray | None = None,
                  clearance_field: np.ndarray | None = None) -> "Problem":
        """The same problem on a new grid ``free`` (the map's shape, obstacles not grown).

        ``grown``: ``free`` already grown by the radius where the caller has it cheaper (a simulator
        grows only what moved), and ``clearance_field`` a lower bound of its clearance; every path is
        still checked exactly against ``free`` (:meth:`accepts`)."""
        free = np.array(free, dtype=bool)   # a copy: the caller may go on changing theirs
        if free.shape != self.shape:
            raise ValueError(f"the new grid must have the map's shape {self.shape}, got {free.shape}")
        if grown is not None and np.shape(grown) != free.shape:
            raise ValueError(f"the grown grid must have the map's shape {free.shape}, got {np.shape(grown)}")
        grown = inflate(free, self.radius) if grown is None else np.array(grown, dtype=bool)
        return replace(self, free=free, grown=grown, clearance_field=clearance_field)

    def moved(self, point) -> "Problem":
        """The same problem from the float point ``point`` (x, y) px (the robot's position); its start
        cell is the one that holds it. Raises :class:`EndpointError` off the map."""
        point, start = self._on_map(point, "start")
        return replace(self, source=point, start=start, clearance_field=self._clearance_made())

    def retargeted(self, point) -> "Problem":
        """The same problem to the float point ``point`` (x, y) px; its goal cell is the one that holds
        it (every point of a free cell of ``grown`` keeps the radius). Raises :class:`EndpointError`."""
        point, goal = self._on_map(point, "goal")
        return replace(self, target=point, goal=goal, clearance_field=self._clearance_made())

    def _clearance_made(self) -> np.ndarray | None:
        """The clearance field a moved endpoint keeps (the grids stay): the one made, or handed in."""
        return self.__dict__.get("clearance", self.clearance_field)

    def _on_map(self, point, role: str) -> tuple[np.ndarray, tuple[int, int]]:
        point = np.asarray(point, dtype=np.float64).reshape(2)
        height, width = self.shape
        if not (np.isfinite(point).all() and 0 < point[0] < width and 0 < point[1] < height):
            raise EndpointError(f"{role} {tuple(point)} is off the map ({width}x{height} px)")
        return point, (int(point[0]), int(point[1]))
