"""Out of the way (:func:`refuge`): where the robot goes when a re-plan finds no way to the goal and
an obstacle is coming at it.

An obstacle *threatens* the robot when the robot lies on its course: within its size, the robot's
radius and the margin of the straight line it runs if it holds its sensed velocity, as far as the
map's diagonal. Holding its course, it will come through there; waiting is no answer (the
corridor's walker, which ignores the robot, pushes it back to the wall behind). A *refuge* is a
cell of the re-plan's grid that the robot can reach (one 4-connected region of ``grown`` with its
cell, the zones drawn in) and that no threatening obstacle's course comes near: the same courses as
zones (``world.zones``) drawn in as the re-plan's are (``occupancy.runs``). Where the nearest one
is within a course's width, a step aside across it gets the robot out of the way (the controller
does that, in open space and in a crowd); where it is farther, the obstacle fills the passage and
the robot goes there, by the grid baseline's route (the compiled grid A*, pulled taut and checked
exactly). Once there, it is off every threatening course and waits for a way to the goal.
"""

import math

import cv2
import numpy as np

from mnhs_taichi.maps.grid import cell_centre
from mnhs_taichi.search.mnhs import mnhs_grid
from mnhs_taichi.sim.occupancy import paint, runs
from mnhs_taichi.sim.replanners import pulled
from mnhs_taichi.sim.world import Sensed, zones


def threats(sensed: Sensed, position, radius: float, margin: float, reach: float) -> np.ndarray:
    """(N,) bool: the moving obstacles whose course, held at their velocity for ``reach`` px, passes
    within their size + ``radius`` + ``margin`` of the point ``position``."""
    position = np.asarray(position, dtype=np.float64)
    speed = np.hypot(*sensed.velocity.T)
    heading = sensed.velocity / np.where(speed > 0, speed, 1.0)[:, None]
    offset = position - sensed.centre
    along = np.clip((offset * heading).sum(axis=1), 0.0, reach)
    miss = np.hypot(*(offset - along[:, None] * heading).T)
    return (speed > 0) & (miss < sensed.rho + np.hypot(*sensed.half.T) + radius + margin)


def courses(sensed: Sensed, reach: float, margin: float) -> Sensed:
    """The obstacles' courses to ``reach`` px ahead as still shapes (``world.zones`` of each held at
    its velocity until it has gone ``reach`` px)."""
    speed = np.hypot(*sensed.velocity.T)
    stretched = sensed.velocity * (reach / np.where(speed > 0, speed, 1.0))[:, None]
    return zones(Sensed(sensed.centre, stretched, sensed.half, sensed.rho, sensed.speed), 1.0, margin)


def refuge(problem, sensed: Sensed, margin: float) -> np.ndarray | None:
    """A route (K, 2) px from the robot (``problem.source``) to the nearest refuge on ``problem``'s
    grids (the zones drawn in), or None: no obstacle threatens the robot, or no refuge is in reach."""
    height, width = problem.shape
    reach = math.hypot(height, width)
    threat = threats(sensed, problem.source, problem.radius, margin, reach)
    if not threat.any():
        return None
    coming = Sensed(sensed.centre[threat], sensed.velocity[threat], sensed.half[threat], sensed.rho[threat],
                    sensed.speed[threat])
    course = courses(coming, reach, margin)
    beyond = course.rho + problem.radius + math.sqrt(2.0)   # px each course is drawn from its core box
    crossed = paint(runs(course, beyond, problem.shape), problem.shape)
    x, y = problem.start
    region = np.zeros((height + 2, width + 2), dtype=np.uint8)
    _, _, _, (x0, y0, w, h) = cv2.floodFill(problem.grown.astype(np.uint8), region, (int(x), int(y)), 1, 0, 0,
                                            4 | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    window = np.s_[y0:y0 + h, x0:x0 + w]   # the region's bounding box
    ys, xs = np.nonzero(region[1:-1, 1:-1][window].astype(bool) & problem.grown[window] & ~crossed[window])
    xs, ys = xs + x0, ys + y0
    if not len(xs):
        return None
    squared = np.square(xs + 0.5 - problem.source[0]) + np.square(ys + 0.5 - problem.source[1])
    k = int(np.argmin(squared))
    if squared[k] <= np.square(2.0 * (beyond + np.hypot(*course.half.T)).max()):
        return None   # a step aside, across the course, gets the robot out of the way: the controller's
    target = (int(xs[k]), int(ys[k]))
    found = mnhs_grid(problem.grown, (int(x), int(y)), target, alpha=1, connectivity=8)
    if not found.found:
        return None
    return pulled(problem.retargeted(cell_centre(np.asarray([target]))[0]), found.path)
