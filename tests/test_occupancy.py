"""The re-planner's grids for a crowd (``sim/occupancy.py``, ``sim/world.zones``), vectorised over
every obstacle, against plain per-cell and per-obstacle references."""

import dataclasses
import math

import cv2
import numpy as np
import pytest

from mnhs_taichi.maps.grid import clearance
from mnhs_taichi.problem import Problem
from mnhs_taichi.sim.occupancy import Occupancy, paint
from mnhs_taichi.sim.world import Sensed, zones


def crowd(rng, count: int, width: int, height: int) -> Sensed:
    """Discs and boxes, some still, some leaving the map."""
    box = rng.random(count) < 0.3
    moving = rng.random(count) < 0.7
    return Sensed(centre=rng.uniform(-10, [width + 10, height + 10], (count, 2)),
                  velocity=np.where(moving[:, None], rng.normal(0, 40, (count, 2)), 0.0),
                  half=np.where(box[:, None], rng.uniform(0.5, 8, (count, 2)), 0.0),
                  rho=np.where(box, 0.0, rng.uniform(1, 12, count)), speed=rng.uniform(0, 60, count))


def plain_zones(sensed: Sensed, horizon: float, margin: float) -> list[tuple]:
    """zones(), one obstacle at a time: copies along the sweep at np.linspace's shares, spaced by at
    most the inscribed radius (2 px at least), each grown by half a spacing and the margin."""
    rows = []
    for k in range(len(sensed)):
        sweep = sensed.velocity[k] * horizon
        length = float(np.hypot(*sweep))
        inner = max(sensed.rho[k] + float(sensed.half[k].min()), 2.0)
        count = 1 + math.ceil(length / inner) if length > 0 else 1
        grow = length / (count - 1) / 2.0 if count > 1 else 0.0
        for share in (np.linspace(0.0, 1.0, count) if count > 1 else [0.0]):
            rows.append((*(sensed.centre[k] + share * sweep), *sensed.half[k], sensed.rho[k] + margin + grow))
    return rows


def plain_cells(shape, zone: Sensed, extra: float) -> np.ndarray:
    """The cells whose unit square comes nearer than rho + ``extra`` to a zone's core box, square by
    square: the gap between two axis-aligned boxes, axis by axis."""
    height, width = shape
    x, y = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    out = np.zeros(shape, dtype=bool)
    for (cx, cy), (hx, hy), rho in zip(zone.centre, zone.half, zone.rho):
        gap_x = np.maximum(np.maximum((cx - hx) - (x + 1.0), x - (cx + hx)), 0.0)
        gap_y = np.maximum(np.maximum((cy - hy) - (y + 1.0), y - (cy + hy)), 0.0)
        out |= np.hypot(gap_x, gap_y) < rho + extra
    return out


@pytest.mark.parametrize("seed", range(4))
def test_zones_of_a_crowd_are_the_plain_copies_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    sensed = crowd(rng, 60, 300, 200)
    zone = zones(sensed, 0.25, 1.0)
    rows = np.array([(*c, *h, r) for c, h, r in zip(zone.centre, zone.half, zone.rho)])
    assert np.array_equal(rows, np.array(plain_zones(sensed, 0.25, 1.0)))
    assert not zone.velocity.any() and len(zones(crowd(rng, 0, 10, 10), 0.25, 1.0)) == 0


@pytest.mark.parametrize("seed, height, width", [(0, 120, 220), (1, 120, 220), (2, 123, 217)])
def test_the_crowd_grids_are_the_per_cell_rule(seed, height, width):
    rng = np.random.default_rng(10 + seed)   # 123 x 217: the field's 4 x 4 blocks overhang the map
    static = np.ones((height, width), dtype=bool)
    static[30:45, 20:70] = False
    radius, keep_clear = 2.5, 9.0
    occupancy = Occupancy(Problem.build(static, radius, (5, 5)), keep_clear=keep_clear)
    zone = zones(crowd(rng, 15, width, height), 0.25, 1.0)
    position = np.array([70.3, 60.8])
    free, grown, field = occupancy.at(zone, position)

    xs, ys = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    near = np.hypot(xs - position[0], ys - position[1])
    in_free = plain_cells(static.shape, zone, 0.0) & (near > keep_clear)
    in_grown = plain_cells(static.shape, zone, radius + math.sqrt(2.0)) & (near > keep_clear - radius - 2.0)
    expected_grown = occupancy.static_grown & ~in_grown
    x, y = int(position[0]), int(position[1])
    expected_grown[y - 1:y + 2, x - 1:x + 2] = static[y - 1:y + 2, x - 1:x + 2]
    assert np.array_equal(free, static & ~in_free)
    assert np.array_equal(grown, expected_grown)
    assert in_free.sum() > 500 and (near <= keep_clear).any()   # the case is not empty
    # The field is a lower bound of the exact clearance of ``grown``, and the static map's clearance
    # where the zones are farther than that (by more than the 4 x 4 blocks' slack, 6 sqrt 2).
    assert np.all(field <= clearance(grown) + 1e-4)
    zone_cells = plain_cells(static.shape, zone, radius + math.sqrt(2.0))
    to_zones = cv2.distanceTransform((~zone_cells).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    far = to_zones > occupancy.static_clearance + 6.0 * math.sqrt(2.0) + 0.5
    assert far.any() and np.array_equal(field[far], occupancy.static_clearance[far])


@pytest.mark.parametrize("count", [3000, 40])   # more cells than their rows hold (running sums), fewer (by index)
def test_painting_runs_counts_overlaps_and_repeats(count):
    rng = np.random.default_rng(5)
    shape = (40, 70)
    row = rng.integers(0, 40, count)
    first = rng.integers(0, 70, count)
    end = np.minimum(first + rng.integers(1, 12, count), 70)
    row, first, end = np.r_[row, row[:20]], np.r_[first, first[:20]], np.r_[end, end[:20]]   # repeated runs
    expected = np.zeros(shape, dtype=bool)
    for r, a, b in zip(row, first, end):
        expected[r, a:b] = True
    assert np.array_equal(paint((row, first, end), shape), expected)
    assert not paint((row[:0], first[:0], end[:0]), shape).any()


@pytest.mark.parametrize("seed, count, height, width",
                         [(0, 15, 120, 220), (1, 400, 123, 217), (2, 3000, 200, 300)])
def test_the_kernel_draws_the_grids_numpy_draws_bit_for_bit(taichi_cpu, monkeypatch, seed, count, height, width):
    from mnhs_taichi import drawing

    rng = np.random.default_rng(40 + seed)
    static = rng.random((height, width)) > 0.02
    static[30:45, 20:70] = False
    static[:12, :12] = True
    occupancy = Occupancy(Problem.build(static, 2.5, (5, 5)), keep_clear=9.0)
    assert drawing.compiled()
    sensed = crowd(rng, count, width, height)
    sensed = Sensed(np.vstack([sensed.centre, [[-4e6, 3e6]]]), np.vstack([sensed.velocity, [[0, 0]]]),
                    np.vstack([sensed.half, [[1.0, 1.0]]]), np.r_[sensed.rho, 2.0], np.r_[sensed.speed, 0.0])
    swept = zones(sensed, 0.25, 1.0)
    assert swept.owner is not None and len(np.unique(swept.owner)) == len(sensed)
    # The kernel draws each obstacle's copies together (zone.owner); the cells do not depend on
    # that: each copy on its own (no owner) and all copies as one group give the same.
    one_group = dataclasses.replace(swept, owner=np.zeros(len(swept), int))
    for zone, position in ((swept, np.array([70.3, 60.8])), (swept, np.array([1.2, 0.4])),
                           (dataclasses.replace(swept, owner=None), np.array([70.3, 60.8])),
                           (one_group, np.array([70.3, 60.8])),
                           (zones(crowd(rng, 0, 1, 1), 0.25, 1.0), np.array([50.5, 50.5]))):
        by_kernel = occupancy.at(zone, position)
        monkeypatch.setattr(drawing, "compiled", lambda: False)
        by_numpy = occupancy.at(zone, position)
        monkeypatch.undo()
        for a, b in zip(by_kernel, by_numpy):
            assert a.dtype == b.dtype and np.array_equal(a, b)
