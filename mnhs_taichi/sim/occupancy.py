"""The planning grids of one scenario: the static problem's grids (the map, and the map grown by the
robot radius once, exactly, with its clearance field) with each re-plan's obstacle zones drawn in."""

import math

import cv2
import numpy as np

from mnhs_taichi import drawing
from mnhs_taichi.sim.world import Sensed


BLOCK = 4   # cells per side of the coarse grid that bounds the clearance field near the zones


class Occupancy:
    """The grids of ``problem`` (the static :class:`~mnhs_taichi.problem.Problem`) with zones drawn
    in; ``keep_clear`` px around the robot are left to the controller."""

    def __init__(self, problem, keep_clear: float):
        self.static = problem.free
        self.radius = problem.radius
        self.keep_clear = keep_clear
        self.static_grown = problem.grown
        self.static_clearance = problem.clearance
        # The same padded to whole BLOCK x BLOCK blocks, seen as (rows of blocks, BLOCK, columns), so
        # that a bound per block, repeated along its row, applies to its cells by broadcasting.
        height, width = self.static.shape
        padded = np.pad(self.static_clearance, ((0, -height % BLOCK), (0, -width % BLOCK)), constant_values=np.inf)
        self.blocks = padded.reshape(padded.shape[0] // BLOCK, BLOCK, padded.shape[1])

    def at(self, zone: Sensed, position) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(free, grown, clearance): the static map with every shape of ``zone`` (``world.zones``)
        blocked, the same grown by the robot radius, and a lower bound of the clearance field of
        ``grown``, for the line-of-sight walk.

        A cell of ``free`` is blocked when its square meets the zone; one of ``grown`` when it comes
        within radius + sqrt 2 of it, which blocks every cell that growing ``free`` by the radius
        would (a blocked square lies within the zone grown by its diagonal). Zone cells within
        ``keep_clear`` px of the robot ``position`` are left free (there the controller keeps the
        robot clear), and so are the robot's own cell and its neighbours in ``grown``: every plan is
        checked exactly against ``free`` with the radius anyway.

        On the CPU backend one kernel launch draws every zone, row by row, into copies of the static
        grids (``drawing.py``). Elsewhere numpy does, with no loop over the zones: each zone's cells in
        one row are a run of columns (:func:`runs`), and the runs of all zones are painted at once
        (:func:`paint`). The two give the same cells (a test holds them to each other bit for bit)."""
        position = np.asarray(position, dtype=np.float64)
        keep_grown = max(self.keep_clear - self.radius - 2.0, 0.0)
        if len(zone) and drawing.compiled():
            free, grown, field = self._drawn(zone, position, keep_grown)
        else:
            shape = self.static.shape
            free = self.static & ~spared(paint(runs(zone, zone.rho, shape), shape), position, self.keep_clear)
            reach = runs(zone, zone.rho + self.radius + math.sqrt(2.0), shape)
            grown = self.static_grown & ~spared(paint(reach, shape), position, keep_grown)
            field = self._bounded(gap_bound(reach, shape)) if len(zone) and len(reach[0]) else (
                self.static_clearance.copy())
        x, y = int(position[0]), int(position[1])
        grown[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2] = self.static[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        return free, grown, field

    def _drawn(self, zone: Sensed, position: np.ndarray, keep_grown: float):
        """:meth:`at`'s grids by the kernel (``drawing.py``): the same cells, the same bound."""
        height, width = self.static.shape
        table = np.column_stack([zone.centre, zone.half, zone.rho, zone.rho + self.radius + math.sqrt(2.0)])
        free, grown = self.static.copy(), self.static_grown.copy()
        near = np.zeros((-(-height // BLOCK), -(-width // BLOCK)), dtype=bool)
        owner = np.arange(len(zone)) if zone.owner is None else zone.owner
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1], True])   # one group per obstacle
        drawing.draw_zones(table, starts, position, self.keep_clear, keep_grown, BLOCK, free, grown, near)
        return free, grown, self._bounded(blocks_bound(near)) if near.any() else self.static_clearance.copy()

    def _bounded(self, coarse: np.ndarray) -> np.ndarray:
        """The static clearance field lowered to ``coarse``, one bound per BLOCK x BLOCK block."""
        height, width = self.static.shape
        field = np.minimum(self.blocks, np.repeat(coarse, BLOCK, axis=1)[:, None, :])
        field = field.reshape(self.blocks.shape[0] * BLOCK, -1)
        return field if field.shape == (height, width) else np.ascontiguousarray(field[:height, :width])


Runs = tuple[np.ndarray, np.ndarray, np.ndarray]   # (row, first column, column after the last), one per run


def runs(shapes: Sensed, reach: np.ndarray, shape: tuple[int, int]) -> Runs:
    """The cells of an (H, W) grid whose square comes nearer than ``reach`` (one per shape) to a
    rounded box of ``shapes`` (its core box; ``reach`` replaces its ``rho``), as runs of columns.

    The square of cell (x, y) comes within ``reach`` of a core box of half size (hx, hy) at (cx, cy)
    when the distance from the cell's centre to the box grown by half a cell is under ``reach``: in
    row y that holds for the centres with |x + 0.5 - cx| < hx + 0.5 + sqrt(reach^2 - e^2), e the
    row's distance to the grown box, one run of columns."""
    height, width = shape
    if not len(shapes):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    cx, cy = shapes.centre[:, 0], shapes.centre[:, 1]
    hx, hy = shapes.half[:, 0], shapes.half[:, 1]
    top = np.floor(cy - hy - reach - 1.0).astype(np.int64)
    span = int(np.ceil(2.0 * (hy + reach).max())) + 3
    rows = top[:, None] + np.arange(span)[None, :]                         # (N, span)
    e = np.maximum(np.abs(rows + 0.5 - cy[:, None]) - hy[:, None] - 0.5, 0.0)
    room = np.square(reach)[:, None] - np.square(e)
    keep = (room > 0) & (rows >= 0) & (rows < height)
    half_width = (hx[:, None] + 0.5 + np.sqrt(np.where(keep, room, 0.0)))[keep]
    centre = np.broadcast_to(cx[:, None], rows.shape)[keep]
    first = np.clip(np.floor(centre - half_width - 0.5).astype(np.int64) + 1, 0, width)
    end = np.clip(np.ceil(centre + half_width - 0.5).astype(np.int64), 0, width)
    row, some = rows[keep], first < end
    return row[some], first[some], end[some]


def paint(cells: Runs, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool, True on the ``cells``. Where the runs hold fewer cells than their rows (a few
    zones), each run's cells are set by flat index. Otherwise (a crowd: many runs, overlapping) each
    run adds one at its first column and takes one away after its last, and the running sum along
    each row is then positive on the runs' cells; only the rows with a run are summed."""
    height, width = shape
    row, first, end = cells
    out = np.zeros(shape, dtype=bool)
    if not len(row):
        return out
    touched = np.zeros(height, dtype=bool)
    touched[row] = True
    length = end - first
    total = int(length.sum())
    if total < int(touched.sum()) * width:
        start = row * width + first
        out.ravel()[np.arange(total) - np.repeat(np.cumsum(length) - length - start, length)] = True
        return out
    rows = np.flatnonzero(touched)
    at = (np.cumsum(touched) - 1)[row] * (width + 1)
    size = len(rows) * (width + 1)
    marks = np.bincount(at + first, minlength=size) - np.bincount(at + end, minlength=size)
    out[rows] = np.cumsum(marks.reshape(len(rows), width + 1)[:, :width], axis=1) > 0
    return out


def spared(blocked: np.ndarray, position: np.ndarray, within: float) -> np.ndarray:
    """``blocked`` with the cells whose centres lie within ``within`` px of ``position`` cleared."""
    height, width = blocked.shape
    x0, y0 = max(math.floor(position[0] - within), 0), max(math.floor(position[1] - within), 0)
    x1, y1 = min(math.ceil(position[0] + within) + 1, width), min(math.ceil(position[1] + within) + 1, height)
    if x0 < x1 and y0 < y1:
        xs, ys = np.arange(x0, x1) + 0.5 - position[0], np.arange(y0, y1) + 0.5 - position[1]
        blocked[y0:y1, x0:x1] &= np.square(xs)[None, :] + np.square(ys)[:, None] > within * within
    return blocked


def gap_bound(cells: Runs, shape: tuple[int, int], block: int = BLOCK) -> np.ndarray:
    """A lower bound of each cell centre's distance to the nearest of ``cells``' cell centres, one
    per ``block`` x ``block`` block of an (H, W) grid, from the exact distance transform of the
    grid of blocks: (ceil(H / block), ceil(W / block)) float32.

    A cell centre lies within (block - 1) / sqrt 2 of its block's centre, so two centres in blocks
    whose centres are D blocks apart are at least block D - (block - 1) sqrt 2 apart."""
    height, width = shape
    row, first, end = cells
    coarse = (-(-height // block), -(-width // block))
    return blocks_bound(paint((row // block, first // block, (end - 1) // block + 1), coarse), block)


def blocks_bound(near: np.ndarray, block: int = BLOCK) -> np.ndarray:
    """:func:`gap_bound` from the grid of blocks ``near`` (True on each block that holds a cell)."""
    distance = cv2.distanceTransform((~near).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.maximum(block * distance - (block - 1) * math.sqrt(2.0), 0.0)
