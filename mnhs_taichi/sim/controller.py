"""The controller (:func:`choose_move`): each tick, the first safe move of drive the plan at top
speed, at half speed, wait, and step aside in one of ``headings`` directions.

A move is *allowed* only if, over the tick, the robot disc stays clear of the static map (exact) and
of every obstacle wherever it can be by the tick's end (its shape grown by its speed times ``dt``:
exact, whatever it does). It is *safe* if, besides, the robot then goes on (along the plan, or
standing after a step aside) for ``lookahead`` s without meeting any obstacle held at its sensed
velocity. The first safe move is taken; if none is safe, the allowed one that meets an obstacle
latest. So the robot slows before a crossing obstacle, waits for a door, and steps out of the way
of one coming at it; it never moves into where an obstacle can be. Waiting is preferred to stepping
aside because it keeps the plan; a step aside makes the next tick re-plan from where the robot stands.
"""

import dataclasses
import itertools
import math

import numpy as np

from mnhs_taichi.geometry.polyline import arc_lengths
from mnhs_taichi.sim.collision import map_contact
from mnhs_taichi.sim.config import SimConfig
from mnhs_taichi.sim.world import Sensed, first_contact_with


def along(path: np.ndarray, distance: float) -> tuple[np.ndarray, int]:
    """The point at arc length ``distance`` along the polyline and the index of the first vertex
    after it (len(path) when the point is the end)."""
    cumulative = arc_lengths(path)
    if distance >= cumulative[-1]:
        return path[-1].copy(), len(path)
    k = int(np.searchsorted(cumulative, distance, side="right"))
    step = float(np.hypot(*(path[k] - path[k - 1])))
    return path[k - 1] + (path[k] - path[k - 1]) * (distance - cumulative[k - 1]) / step, k


def pieces(path: np.ndarray, speed: float, duration: float):
    """The robot driving ``path`` at ``speed`` for ``duration`` s (standing at its end after), as
    (s0, s1, a, b) pieces."""
    out, s = [], 0.0
    for a, b in itertools.pairwise(path):
        if s >= duration:
            break
        length = float(np.hypot(*(b - a)))
        if length == 0:
            continue
        s1 = s + length / speed
        if s1 > duration:
            b, s1 = a + (b - a) * (duration - s) / (s1 - s), duration
        out.append((s, s1, a, b))
        s = s1
    if s < duration:
        out.append((s, duration, path[-1] if not out else out[-1][3], path[-1] if not out else out[-1][3]))
    return out


@dataclasses.dataclass(frozen=True)
class Move:
    """One tick's move: to ``point``, the plan left from there (None: off the plan), and ``kind``."""

    point: np.ndarray
    plan: np.ndarray | None
    kind: str
    safe: bool


def choose_move(position, plan, sensed: Sensed, static: np.ndarray, robot, dt: float,
                config: SimConfig = SimConfig()) -> Move:  # noqa: B008 (frozen)
    """The first safe move of drive, slow, wait, step aside (see the module), else the allowed one
    that meets an obstacle latest, else wait."""
    radius, speed = robot.radius, robot.speed
    lookahead = config.lookahead
    position = np.asarray(position, dtype=np.float64)
    reach = sensed.speed * dt + config.safety   # wherever each obstacle can be by the end of the tick

    def allowed(b) -> bool:   # clear of every obstacle wherever it can be during the tick
        return not math.isfinite(first_contact_with(sensed, [(0.0, dt, position, b)], radius, reach, still=True))

    candidates = []
    if plan is not None and len(plan) > 1:
        for kind, fraction in (("drive", 1.0), ("slow", 0.5)):
            point, k = along(plan, speed * dt * fraction)
            if k > 1 and k < len(plan) + 1 and math.isfinite(map_contact(static, position, point, 0.0, dt, radius)):
                point, k = plan[1].copy(), 2   # cutting the corner would touch the map: stop at it
            rest = np.vstack([point, plan[k:]])
            candidates.append((kind, point, rest, pieces(np.vstack([position, rest]), speed * fraction, lookahead)))
    candidates.append(("wait", position, plan, [(0.0, lookahead, position, position)]))
    ahead = plan[1] - position if plan is not None and len(plan) > 1 else np.zeros(2)
    heading = math.atan2(ahead[1], ahead[0])
    angles = heading + 2 * math.pi * np.arange(config.headings) / config.headings
    angles = angles[np.argsort(np.abs(np.angle(np.exp(1j * (angles - heading)))), kind="stable")]
    for angle in angles:
        point = position + speed * dt * np.array([math.cos(angle), math.sin(angle)])
        candidates.append(("step aside", point, None, [(0.0, dt, position, point), (dt, lookahead, point, point)]))
    # Allowed moves, safe ones first; among the rest the latest predicted contact. The lookahead keeps
    # the tick's reach from every obstacle too, so the next tick still has an allowed move.
    best, best_time, fallback, fallback_time = None, -math.inf, None, -math.inf
    for kind, point, rest, route in candidates:
        map_ok = point is position or not math.isfinite(map_contact(static, position, point, 0.0, dt, radius))
        if not map_ok:
            continue
        if allowed(point):
            meets = first_contact_with(sensed, route, radius, reach)
            if meets >= lookahead:
                return Move(point, rest, kind, True)
            if meets > best_time:
                best, best_time = Move(point, rest, kind, False), meets
        elif best is None:
            meets = first_contact_with(sensed, route, radius, config.safety)
            if meets > fallback_time:
                fallback, fallback_time = Move(point, rest, kind, False), meets
    return best if best is not None else fallback if fallback is not None else Move(position, plan, "stuck", False)
