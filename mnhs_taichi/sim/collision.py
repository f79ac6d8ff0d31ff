"""The exact collision check of a run (SPEC, "Dynamic scenarios"), continuous in time.

Within a tick the robot moves in a straight line; an obstacle moves along its polyline, so the tick
is cut where an obstacle passes a route vertex, and in each piece both move linearly. The robot
centre relative to the obstacle centre then moves on a line, and the robot disc overlaps

- a disc of radius R when that point is closer than ``radius + R`` to it: a quadratic;
- a box (or a static obstacle square) when it is closer than ``radius`` to the box: the open
  rounded box, the union of two open rectangles and four open corner discs, each entered at a time
  found exactly (slabs, quadratics).

Touching is not overlap: every test is strict. Nothing is sampled.
"""

import itertools
import math
from dataclasses import dataclass

import numpy as np

from mnhs_taichi.sim.scenario import Obstacle


@dataclass(frozen=True)
class Contact:
    """The first moment ``time`` s of an overlap, with ``what``: "obstacle k" or "map"."""

    time: float
    what: str


def _slab(r0: np.ndarray, v: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times (open interval) at which r0 + s v lies strictly inside the box |x| < half: (B,) each."""
    lo = np.full(len(r0), -math.inf)
    hi = np.full(len(r0), math.inf)
    for axis in (0, 1):
        moving = v[:, axis] != 0
        inside = np.abs(r0[:, axis]) < half[:, axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-half[:, axis] - r0[:, axis]) / v[:, axis]
            t2 = (half[:, axis] - r0[:, axis]) / v[:, axis]
        lo = np.where(moving, np.maximum(lo, np.minimum(t1, t2)), np.where(inside, lo, math.inf))
        hi = np.where(moving, np.minimum(hi, np.maximum(t1, t2)), np.where(inside, hi, -math.inf))
    return lo, hi


def _disc(r0: np.ndarray, v: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times (open interval) at which |r0 + s v| < rho: (B,) each, empty as (inf, -inf)."""
    a = np.einsum("ij,ij->i", v, v)
    b = np.einsum("ij,ij->i", r0, v)
    c = np.einsum("ij,ij->i", r0, r0) - rho * rho
    lo = np.full(len(r0), math.inf)
    hi = np.full(len(r0), -math.inf)
    still = a == 0
    lo[still & (c < 0)], hi[still & (c < 0)] = -math.inf, math.inf
    disc = b * b - a * c
    moving = ~still & (disc > 0)
    root = np.sqrt(np.where(moving, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(moving, (-b - root) / a, lo)
        hi = np.where(moving, (-b + root) / a, hi)
    return lo, hi


def _first_entry(intervals, duration: float) -> float:
    """The earliest s in [0, duration] inside any open interval, inf if none meets it."""
    best = math.inf
    for lo, hi in intervals:
        meets = (lo < hi) & (lo < duration) & (hi > 0)
        if meets.any():
            best = min(best, float(np.min(np.maximum(lo[meets], 0.0))))
    return best


def box_entry(r0: np.ndarray, v: np.ndarray, half: np.ndarray, radius, duration: float) -> float:
    """The first s in [0, duration] at which a disc of ``radius`` centred at r0 + s v overlaps a box
    |x| <= half centred at the origin (rows: B boxes), inf if never. r0, half (B, 2); v (2,) or (B, 2);
    ``radius`` one number or one per row (B,). A box of half size 0 is a point, so a disc of radius
    R is the box 0 met by a disc of R + radius."""
    r0 = np.asarray(r0, dtype=np.float64).reshape(-1, 2)
    half = np.asarray(half, dtype=np.float64).reshape(-1, 2)
    v = np.broadcast_to(np.asarray(v, dtype=np.float64), r0.shape)
    rho = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(r0),))
    if math.isfinite(duration):
        # Broad phase: every part below lies inside the box grown by the radius, so a row whose
        # motion's bounding box misses that box (with a margin far beyond rounding) cannot enter.
        # Even with one or two rows it pays: most of the controller's tests meet nothing, and a
        # dozen array operations answer them instead of a hundred.
        end = r0 + v * max(duration, 0.0)
        reach = half + rho[:, None]
        slack = 1e-9 * (1.0 + np.abs(r0) + np.abs(end) + reach)
        near = ((np.minimum(r0, end) < reach + slack) & (np.maximum(r0, end) > -reach - slack)).all(axis=1)
        if not near.any():
            return math.inf
        r0, v, half, rho = r0[near], v[near], half[near], rho[near]
    zero = np.zeros(len(r0))
    parts = [_slab(r0, v, half + np.stack([rho, zero], axis=1)), _slab(r0, v, half + np.stack([zero, rho], axis=1))]
    if np.any(rho > 0):
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                parts.append(_disc(r0 - half * [sx, sy], v, rho))
    return _first_entry(parts, duration)


def disc_entry(r0: np.ndarray, v: np.ndarray, reach: float, duration: float) -> float:
    """The first s in [0, duration] at which |r0 + s v| < reach, inf if never."""
    lo, hi = _disc(np.asarray(r0, dtype=np.float64).reshape(1, 2), np.asarray(v, dtype=np.float64).reshape(1, 2),
                   np.array([reach]))
    return _first_entry([(lo, hi)], duration)


def obstacle_contact(a, b, t0: float, t1: float, radius: float, obstacle: Obstacle) -> float:
    """The first time in [t0, t1] at which the robot disc (``radius``), moving in a straight line
    from a (at t0) to b (at t1), overlaps ``obstacle``; inf if it does not."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    cuts = np.concatenate([[t0], obstacle.turns(t0, t1), [t1]])
    robot_v = (b - a) / (t1 - t0) if t1 > t0 else np.zeros(2)
    for s0, s1 in itertools.pairwise(cuts):
        p0, p1 = obstacle.position(s0), obstacle.position(s1)
        duration = s1 - s0
        obstacle_v = (p1 - p0) / duration if duration > 0 else np.zeros(2)
        r0 = a + robot_v * (s0 - t0) - p0
        v = robot_v - obstacle_v
        if obstacle.shape == "disc":
            s = disc_entry(r0, v, radius + obstacle.radius, duration)
        else:
            s = box_entry(r0, v, np.asarray(obstacle.size) / 2.0, radius, duration)
        if math.isfinite(s):
            return s0 + s
    return math.inf


def map_contact(free: np.ndarray, a, b, t0: float, t1: float, radius: float) -> float:
    """The first time in [t0, t1] at which the robot disc, moving from a to b, overlaps an obstacle
    square of ``free`` (H, W) bool or leaves the map (outside is obstacle); inf if never."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    height, width = free.shape
    reach = radius + 1.0
    x0, x1 = math.floor(min(a[0], b[0]) - reach), math.ceil(max(a[0], b[0]) + reach)
    y0, y1 = math.floor(min(a[1], b[1]) - reach), math.ceil(max(a[1], b[1]) + reach)
    cols, rows = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
    inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    blocked = ~inside
    blocked[inside] = ~free[rows[inside], cols[inside]]
    if not blocked.any():
        return math.inf
    centres = np.stack([cols[blocked] + 0.5, rows[blocked] + 0.5], axis=1)
    duration = t1 - t0
    v = (b - a) / duration if duration > 0 else np.zeros(2)
    s = box_entry(a - centres, v, np.full((len(centres), 2), 0.5), radius, max(duration, 0.0))
    return t0 + s


def first_contact(trajectory: np.ndarray, radius: float, obstacles, free: np.ndarray | None = None):
    """The first :class:`Contact` of a run, or None. ``trajectory`` (T, 3): rows (t, x, y), the
    robot moving in a straight line between rows; ``obstacles``: :class:`Obstacle` s; ``free``: the
    static map (None: none)."""
    return next(iter(contacts(trajectory, radius, obstacles, free)), None)


class CheckInterrupted(Exception):
    """The whole-run check stopped early (``should_stop``): ``found`` so far, every tick before
    ``until`` s checked."""

    def __init__(self, found: list, until: float):
        super().__init__(f"collision check stopped at {until:g} s")
        self.found, self.until = found, until


POLL_TICKS = 64   # ticks between two polls of should_stop


def contacts(trajectory: np.ndarray, radius: float, obstacles, free: np.ndarray | None = None,
             should_stop=None) -> list[Contact]:
    """Every collision of a run: one :class:`Contact` per tick and thing hit (the first moment in that
    tick), in time order.

    Each obstacle's centre at every tick comes from one vectorised call; a tick is checked exactly
    only against the obstacles that could reach the robot's segment in it (centre within the robot
    radius, the obstacle's extent and the distance it covers in the tick), so a crowd costs little
    more than its neighbours. ``should_stop`` is polled every ``POLL_TICKS`` ticks
    (:class:`CheckInterrupted`)."""
    trajectory = np.asarray(trajectory, dtype=np.float64)
    found = []
    times = trajectory[:, 0]
    if obstacles and len(trajectory) > 1:
        centres = np.stack([ob.position(times) for ob in obstacles], axis=1)   # (T, K, 2)
        extent = np.array([ob.radius if ob.shape == "disc" else math.hypot(*ob.size) / 2.0 for ob in obstacles])
        speed = np.array([ob.speed for ob in obstacles])
    for tick, ((t0, ax, ay), (t1, bx, by)) in enumerate(itertools.pairwise(trajectory)):
        if should_stop is not None and tick % POLL_TICKS == 0 and should_stop():
            raise CheckInterrupted(sorted(found, key=lambda contact: contact.time), float(t0))
        a, b = (ax, ay), (bx, by)
        if obstacles:
            near = _near(np.array(a), np.array(b), centres[tick], radius + extent + speed * (t1 - t0) + 1e-9)
            for k in np.flatnonzero(near):
                t = obstacle_contact(a, b, t0, t1, radius, obstacles[k])
                if math.isfinite(t):
                    found.append(Contact(t, f"obstacle {k}"))
        if free is not None:
            t = map_contact(free, a, b, t0, t1, radius)
            if math.isfinite(t):
                found.append(Contact(t, "map"))
    return sorted(found, key=lambda contact: contact.time)


def _near(a: np.ndarray, b: np.ndarray, centres: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(K,) bool: the centres within ``reach`` of the segment a-b."""
    d = b - a
    length2 = float(d @ d)
    t = np.clip((centres - a) @ d / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(centres))
    gap = np.hypot(*(a + t[:, None] * d - centres).T)
    return gap <= reach
