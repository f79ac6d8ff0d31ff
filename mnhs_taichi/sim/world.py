"""The world the robot senses: every obstacle's position and velocity at a moment (:func:`sense`),
the zones where they will be if they hold their velocity (:func:`zones`), when the robot would first
meet one (:func:`first_contact_with`), and the traffic of another seed (:func:`shifted`)."""

import dataclasses
import math

import numpy as np

from mnhs_taichi.sim.collision import box_entry
from mnhs_taichi.sim.scenario import Obstacle, Scenario


@dataclasses.dataclass(frozen=True)
class Sensed:
    """The obstacles as sensed at one moment, one row each: every shape is a rounded box, a core box
    of half size ``half`` (0 for a disc) grown by ``rho`` (a disc's radius, 0 for a box), with its
    ``centre``, ``velocity`` and ``speed`` (constant along its route). Zones (:func:`zones`) also
    name the ``owner`` of each: the obstacle it is a copy of, the copies of one obstacle together."""

    centre: np.ndarray
    velocity: np.ndarray
    half: np.ndarray
    rho: np.ndarray
    speed: np.ndarray
    owner: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.rho)


def sense(obstacles, t: float) -> Sensed:
    """Every obstacle's position and velocity at time t."""
    n = len(obstacles)
    return Sensed(
        centre=np.array([ob.position(t) for ob in obstacles]).reshape(n, 2),
        velocity=np.array([ob.velocity(t) for ob in obstacles]).reshape(n, 2),
        half=np.array([np.asarray(ob.size) / 2.0 if ob.shape == "box" else (0.0, 0.0) for ob in obstacles]).reshape(n, 2),
        rho=np.array([ob.radius if ob.shape == "disc" else 0.0 for ob in obstacles]),
        speed=np.array([ob.speed for ob in obstacles]))


class Traffic:
    """What :func:`sense` says at every tick k (t = k dt), made ``BLOCK`` ticks at a time: one
    vectorised call an obstacle per block instead of two a tick, so a crowd costs the simulation
    little per tick. The values are :func:`sense`'s, bit for bit."""

    BLOCK = 256

    def __init__(self, obstacles, dt: float):
        self.obstacles, self.dt = list(obstacles), dt
        still = sense(self.obstacles, 0.0)
        self.half, self.rho, self.speed = still.half, still.rho, still.speed
        self.first, self.centres, self.velocities = None, None, None

    def at(self, tick: int) -> Sensed:
        n = len(self.obstacles)
        if self.first is None or not 0 <= tick - self.first < self.BLOCK:
            self.first = tick
            times = (tick + np.arange(self.BLOCK)) * self.dt
            self.centres = np.zeros((self.BLOCK, n, 2))
            self.velocities = np.zeros((self.BLOCK, n, 2))
            for j, ob in enumerate(self.obstacles):
                self.centres[:, j], self.velocities[:, j] = ob.position(times), ob.velocity(times)
        k = tick - self.first
        return Sensed(centre=self.centres[k], velocity=self.velocities[k], half=self.half, rho=self.rho,
                      speed=self.speed)


def zones(sensed: Sensed, horizon: float, margin: float) -> Sensed:
    """Where each obstacle will be over the next ``horizon`` s if it holds its velocity, as still
    shapes: copies of it at points along that sweep, spaced by at most its inscribed radius and each
    grown by half a spacing (and ``margin`` px), so together they cover the swept shape.

    One set of array operations for every obstacle at once (a crowd of a thousand costs a few ms);
    copy i of an obstacle with ``count`` copies sits at the share i / (count - 1) of its sweep, as
    ``np.linspace`` places it."""
    sweep = sensed.velocity * horizon
    length = np.hypot(sweep[:, 0], sweep[:, 1])
    inner = np.maximum(sensed.rho + sensed.half.min(axis=1, initial=np.inf), 2.0)
    count = np.where(length > 0, 1 + np.ceil(length / inner), 1).astype(np.int64)
    gaps = np.maximum(count - 1, 1)
    owner = np.repeat(np.arange(len(sensed)), count)
    index = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)
    share = np.where(index == count[owner] - 1, 1.0, index * (1.0 / gaps[owner]))
    share[count[owner] == 1] = 0.0
    grow = np.where(count > 1, length / gaps / 2.0, 0.0)
    return Sensed(centre=sensed.centre[owner] + share[:, None] * sweep[owner], velocity=np.zeros((len(owner), 2)),
                  half=sensed.half[owner].reshape(-1, 2), rho=(sensed.rho + margin + grow)[owner].astype(float),
                  speed=sensed.speed[owner].astype(float), owner=owner)


def first_contact_with(sensed: Sensed, pieces, radius: float, grow=0.0, still: bool = False) -> float:
    """The first time s >= 0 at which the robot disc meets a sensed obstacle grown by ``grow`` px
    (one number or one per obstacle), inf if never. ``pieces``: (s0, s1, a, b), the robot moving
    straight from a at s0 to b at s1; obstacles move on at their velocity, or stand (``still``)."""
    if not len(sensed):
        return math.inf
    velocity = np.zeros_like(sensed.velocity) if still else sensed.velocity
    for s0, s1, a, b in pieces:
        duration = s1 - s0
        step = (np.asarray(b) - a) / duration if duration > 0 else np.zeros(2)
        r0 = np.asarray(a) - (sensed.centre + velocity * s0)
        s = box_entry(r0, step - velocity, sensed.half, sensed.rho + radius + grow, duration)
        if math.isfinite(s):
            return s0 + s
    return math.inf


def nearest_gap(sensed: Sensed, position) -> float:
    """px from the point ``position`` to the nearest sensed obstacle's edge (inf with none)."""
    offset = np.abs(np.asarray(position) - sensed.centre) - sensed.half
    gaps = np.hypot(*np.maximum(offset, 0.0).T) - sensed.rho
    return float(gaps.min()) if len(gaps) else math.inf


def shifted(scenario: Scenario, seed: int) -> Scenario:
    """The scenario for run ``seed``: as written for its own seed, otherwise every obstacle's phase
    moved by a random share of its period (drawn from ``seed``), so each seed meets another traffic."""
    if seed == scenario.seed:
        return scenario
    rng = np.random.default_rng(seed)
    obstacles = []
    for ob in scenario.obstacles:
        offset = rng.uniform(0.0, ob.period / ob.speed) if ob.speed > 0 and ob.period > 0 else 0.0
        obstacles.append(Obstacle(shape=ob.shape, path=ob.path, speed=ob.speed, mode=ob.mode, phase=ob.phase + offset,
                                  radius=ob.radius, size=ob.size))
    return dataclasses.replace(scenario, obstacles=tuple(obstacles), seed=seed)
