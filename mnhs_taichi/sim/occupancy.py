"""The planning grids of one scenario: the static problem's grids (the map, and the map grown by the
robot radius once, exactly, with its clearance field) with each re-plan's obstacle zones drawn in."""

import math

import numpy as np

from mnhs_taichi.sim.world import Sensed


class Occupancy:
    """The grids of ``problem`` (the static :class:`~mnhs_taichi.problem.Problem`) with zones drawn
    in; ``keep_clear`` px around the robot are left to the controller; the clearance field is kept
    up to ``cap`` px."""

    def __init__(self, problem, keep_clear: float, cap: float):
        self.static = problem.free
        self.radius = problem.radius
        self.keep_clear = keep_clear
        self.cap = cap
        self.static_grown = problem.grown
        self.static_clearance = np.minimum(problem.clearance, cap)

    def at(self, zone: Sensed, position) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(free, grown, clearance): the static map with every shape of ``zone`` (``world.zones``)
        blocked, the same grown by the robot radius, and a lower bound of the clearance field of
        ``grown`` (capped at ``cap`` px), for the line-of-sight walk.

        A cell of ``free`` is blocked when its square meets the zone; one of ``grown`` when it comes
        within radius + sqrt 2 of it, which blocks every cell that growing ``free`` by the radius
        would (a blocked square lies within the zone grown by its diagonal). Zone cells within
        ``keep_clear`` px of the robot ``position`` are left free (there the controller keeps the
        robot clear), and so are the robot's own cell and its neighbours in ``grown``: every plan is
        checked exactly against ``free`` with the radius anyway."""
        free, grown = self.static.copy(), self.static_grown.copy()
        field = self.static_clearance.copy()
        height, width = free.shape
        position = np.asarray(position, dtype=np.float64)
        clear_free, clear_grown = self.keep_clear, self.keep_clear - self.radius - 2.0
        for centre, half, rho in zip(zone.centre, zone.half, zone.rho):
            reach = rho + self.radius + math.sqrt(2.0)   # the zone in ``grown``; ``rho`` in ``free``
            pad = reach + 1.0 + self.cap
            x0, y0 = np.floor(centre - half - pad).astype(int)
            x1, y1 = np.ceil(centre + half + pad).astype(int)
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
            if x0 >= x1 or y0 >= y1:
                continue
            window = np.s_[y0:y1, x0:x1]
            xs, ys = np.arange(x0, x1, dtype=np.float32) + 0.5, np.arange(y0, y1, dtype=np.float32) + 0.5
            dx = np.maximum(np.abs(xs - centre[0]) - half[0], 0.0)   # cell centre to the zone's core box
            dy = np.maximum(np.abs(ys - centre[1]) - half[1], 0.0)
            # A cell's square meets a zone when the square's nearest point is within its reach.
            to_square = np.square(np.maximum(dx - 0.5, 0.0))[None, :] + np.square(np.maximum(dy - 0.5, 0.0))[:, None]
            blocks_free, blocks_grown = to_square < rho * rho, to_square < reach * reach
            near = np.square(xs - position[0])[None, :] + np.square(ys - position[1])[:, None]
            if near.min() <= clear_free * clear_free:
                blocks_free &= near > clear_free * clear_free
                blocks_grown &= near > max(clear_grown, 0.0) ** 2
            free[window] &= ~blocks_free
            grown[window] &= ~blocks_grown
            # Blocked centres of ``grown`` lie within reach + 0.71 of the core.
            to_core = np.sqrt(np.square(dx)[None, :] + np.square(dy)[:, None])
            np.minimum(field[window], np.maximum(to_core - (reach + 0.75), 0.0), out=field[window])
        x, y = int(position[0]), int(position[1])
        grown[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2] = self.static[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        return free, grown, field
