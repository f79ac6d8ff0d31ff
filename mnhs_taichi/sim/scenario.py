"""Dynamic scenarios (SPEC, "Dynamic scenarios"): the TOML file, checked, and the obstacles' motion.

An obstacle's centre at time t is a pure function of its entry: it runs along its polyline ``path``
at constant ``speed``, arc length ``speed * (t + phase)``, reflected at the ends ("pingpong") or
around the closed polygon ("loop"). A path of one point, or speed 0, is a static obstacle.
"""

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mnhs_taichi.errors import ScenarioError
from mnhs_taichi.geometry.polyline import arc_lengths, points_at

SHAPES = ("disc", "box")
MODES = ("pingpong", "loop")


@dataclass(frozen=True)
class Obstacle:
    """A disc (``radius``) or an axis-aligned box (``size`` = (w, h), centred) moving along ``path``."""

    shape: str
    path: np.ndarray
    speed: float = 0.0
    mode: str = "pingpong"
    phase: float = 0.0
    radius: float = 0.0
    size: tuple[float, float] = (0.0, 0.0)
    _route: np.ndarray = field(init=False, repr=False, compare=False)   # the polyline, closed for "loop"
    _along: np.ndarray = field(init=False, repr=False, compare=False)   # arc length at its vertices

    def __post_init__(self):
        points = self.path if self.mode == "pingpong" or len(self.path) < 2 else np.vstack([self.path, self.path[:1]])
        object.__setattr__(self, "_route", points)
        object.__setattr__(self, "_along", arc_lengths(points))

    @property
    def length(self) -> float:
        """The route's length px (the closed polygon's for "loop")."""
        return float(self._along[-1])

    @property
    def period(self) -> float:
        """Arc length px after which the motion repeats (0 for a static obstacle)."""
        return 2.0 * self.length if self.mode == "pingpong" else self.length

    def _arc(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Arc length along the route at times t, and the direction of travel (+1 or -1)."""
        s = self.speed * (np.asarray(t, dtype=np.float64) + self.phase)
        if self.period == 0.0:
            return np.zeros_like(s), np.ones_like(s)
        s = np.mod(s, self.period)
        if self.mode == "pingpong":
            back = s > self.length
            return np.where(back, self.period - s, s), np.where(back, -1.0, 1.0)
        return s, np.ones_like(s)

    def position(self, t) -> np.ndarray:
        """The centre (x, y) px at time t s; t may be an array (then (T, 2))."""
        s, _ = self._arc(t)
        return points_at(self._route, s, self._along)

    def velocity(self, t) -> np.ndarray:
        """The centre's velocity (vx, vy) px/s at time t (between two route vertices)."""
        s, sign = self._arc(t)
        if self.period == 0.0:
            return np.zeros(np.shape(s) + (2,))
        route, along = self._route, self._along
        segment = np.clip(np.searchsorted(along, s, side="right") - 1, 0, len(route) - 2)
        if self.mode == "pingpong":   # on the way back, the segment ending at s
            segment = np.where(sign < 0, np.clip(np.searchsorted(along, s, side="left") - 1, 0, len(route) - 2),
                               segment)
        step = route[segment + 1] - route[segment]
        unit = step / np.maximum(np.hypot(step[..., 0], step[..., 1]), 1e-300)[..., None]
        return unit * (self.speed * sign)[..., None]

    def turns(self, t0: float, t1: float) -> np.ndarray:
        """The times in the open interval (t0, t1) at which the obstacle passes a route vertex (where
        its velocity may change); between them it moves in a straight line at constant speed."""
        if self.period == 0.0 or t1 <= t0:
            return np.zeros(0)
        marks = self._along[:-1]
        if self.mode == "pingpong":   # the vertices on the way out, then on the way back
            marks = np.concatenate([self._along, self.period - self._along[1:-1]])
        s0, s1 = self.speed * (t0 + self.phase), self.speed * (t1 + self.phase)
        first, last = math.floor(s0 / self.period), math.floor(s1 / self.period)
        arcs = (np.arange(first, last + 1)[:, None] * self.period + marks[None, :]).ravel()
        arcs = arcs[(arcs > s0) & (arcs < s1)]
        return np.unique(arcs / self.speed - self.phase)


@dataclass(frozen=True)
class Robot:
    radius: float
    speed: float


@dataclass(frozen=True)
class Scenario:
    """A scenario file, checked: ``map`` as given (a path or a name in maps/), cells ``start`` and
    ``goal`` (x, y), the robot, the tick ``dt`` s, the ``time_limit`` s, the seed, the obstacles."""

    name: str
    map: str
    start: tuple[int, int]
    goal: tuple[int, int]
    robot: Robot
    dt: float
    time_limit: float
    seed: int
    obstacles: tuple[Obstacle, ...]
    folder: Path = Path(".")

    def map_path(self, maps: Path | None = None) -> Path:
        """The map file: ``map`` relative to the scenario's folder, else as given, else a name in
        ``maps`` (the project's maps/)."""
        given = Path(self.map)
        for candidate in (self.folder / given, given, *([maps / given] if maps is not None else [])):
            if candidate.exists():
                return candidate
        raise ScenarioError(f"{self.folder / (self.name + '.toml')}: map: {self.map} not found")


def _number(table: dict, key: str, where: str, low: float = -math.inf, strictly: bool = False,
            default=None, integer: bool = False) -> float:
    value = table.get(key, default)
    name = f"{where}{key}"
    if value is None:
        raise ScenarioError(f"{name}: missing")
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise ScenarioError(f"{name}: must be {'an integer' if integer else 'a number'}, got {value!r}")
    if not math.isfinite(value):
        raise ScenarioError(f"{name}: must be a finite number, got {value!r}")
    if value < low or (strictly and value == low):
        raise ScenarioError(f"{name}: must be {'>' if strictly else '>='} {low:g}, got {value!r}")
    return value


def _point(value, name: str, integer: bool = False) -> tuple:
    kind = int if integer else (int, float)
    if (not isinstance(value, list) or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, kind) or not math.isfinite(v) for v in value)):
        raise ScenarioError(f"{name}: must be [x, y]{' (integers)' if integer else ''}, got {value!r}")
    return tuple(value)


def _obstacle(entry, k: int) -> Obstacle:
    where = f"obstacles[{k}]."
    if not isinstance(entry, dict):
        raise ScenarioError(f"obstacles[{k}]: must be a table")
    unknown = set(entry) - {"shape", "radius", "size", "path", "speed", "mode", "phase"}
    if unknown:
        raise ScenarioError(f"{where}{min(unknown)}: unknown field")
    shape = entry.get("shape")
    if shape not in SHAPES:
        raise ScenarioError(f"{where}shape: must be one of {', '.join(SHAPES)}, got {shape!r}")
    path = entry.get("path")
    if not isinstance(path, list) or not path:
        raise ScenarioError(f"{where}path: must be a list of at least one [x, y] point")
    points = np.array([_point(p, f"{where}path[{i}]") for i, p in enumerate(path)], dtype=np.float64)
    mode = entry.get("mode", "pingpong")
    if mode not in MODES:
        raise ScenarioError(f"{where}mode: must be one of {', '.join(MODES)}, got {mode!r}")
    extra = {}
    if shape == "disc":
        extra["radius"] = float(_number(entry, "radius", where, 0.0, strictly=True))
    else:
        size = _point(entry.get("size"), f"{where}size")
        if min(size) <= 0:
            raise ScenarioError(f"{where}size: both sides must be > 0, got {list(size)}")
        extra["size"] = (float(size[0]), float(size[1]))
    return Obstacle(shape=shape, path=points, speed=float(_number(entry, "speed", where, 0.0, default=0.0)),
                    mode=mode, phase=float(_number(entry, "phase", where, default=0.0)), **extra)


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a scenario file; :class:`ScenarioError` ("<file>: <field>: <problem>") when
    it is missing, not TOML, or a field is missing, of the wrong kind or out of range."""
    from mnhs_taichi.maps import MAPS, locate

    path = locate(path, MAPS / "scenarios")   # a bare name: a shipped scenario
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{path}: cannot be read ({error.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{path}: not valid TOML ({error})") from None
    try:
        return _scenario(data, path)
    except ScenarioError as error:
        raise ScenarioError(f"{path}: {error}") from None


def _scenario(data: dict, path: Path) -> Scenario:
    unknown = set(data) - {"map", "start", "goal", "robot", "sim", "obstacles"}
    if unknown:
        raise ScenarioError(f"{min(unknown)}: unknown field")
    if not isinstance(data.get("map"), str) or not data["map"]:
        raise ScenarioError("map: must be a file path or a map name")
    start = _point(data.get("start"), "start", integer=True)
    goal = _point(data.get("goal"), "goal", integer=True)
    robot, sim = data.get("robot", {}), data.get("sim", {})
    for name, table, known in (("robot", robot, {"radius", "speed"}), ("sim", sim, {"dt", "time_limit", "seed"})):
        if not isinstance(table, dict):
            raise ScenarioError(f"{name}: must be a table")
        if set(table) - known:
            raise ScenarioError(f"{name}.{min(set(table) - known)}: unknown field (known: {', '.join(sorted(known))})")
    robot = Robot(radius=float(_number(robot, "radius", "robot.", 0.0, default=0.0)),
                  speed=float(_number(robot, "speed", "robot.", 0.0, strictly=True)))
    dt = float(_number(sim, "dt", "sim.", 0.0, strictly=True))
    time_limit = float(_number(sim, "time_limit", "sim.", 0.0, strictly=True))
    if dt > time_limit:
        raise ScenarioError(f"sim.dt: must be at most sim.time_limit ({time_limit:g}), got {dt:g}")
    seed = int(_number(sim, "seed", "sim.", 0, default=0, integer=True))
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ScenarioError("obstacles: must be an array of tables ([[obstacles]])")
    return Scenario(name=path.stem, map=data["map"], start=start, goal=goal, robot=robot, dt=dt,
                    time_limit=time_limit, seed=seed, obstacles=tuple(_obstacle(e, k) for k, e in enumerate(obstacles)),
                    folder=path.parent)


MAX_TICKS = 200_000   # time_limit / dt: a day of 0.5 s ticks, and a run still ends


def check_on_map(scenario: Scenario, shape: tuple[int, int]) -> None:
    """The bounds a scenario must keep on its map (H, W) and tick, checked before anything runs
    (:class:`ScenarioError` naming the field): at most ``MAX_TICKS`` ticks; no speed that crosses
    the whole map within one tick (the diagonal / dt); no obstacle over the robot at the start at
    t = 0, and no static one over the goal."""
    from mnhs_taichi.sim.collision import obstacle_contact

    where = f"{scenario.folder / (scenario.name + '.toml')}: "
    ticks = scenario.time_limit / scenario.dt
    if ticks > MAX_TICKS:
        raise ScenarioError(f"{where}sim.dt: {scenario.dt:g} s gives {ticks:.3g} ticks in sim.time_limit "
                            f"{scenario.time_limit:g} s; at most {MAX_TICKS}")
    fastest = math.hypot(*shape) / scenario.dt
    if scenario.robot.speed > fastest:
        raise ScenarioError(f"{where}robot.speed: must be at most {fastest:.6g} px/s on this map with dt "
                            f"{scenario.dt:g} s (faster crosses the whole map within one tick), got {scenario.robot.speed:g}")
    start = np.add(scenario.start, 0.5)
    goal = np.add(scenario.goal, 0.5)
    radius = scenario.robot.radius
    for k, ob in enumerate(scenario.obstacles):
        if ob.speed > fastest:
            raise ScenarioError(f"{where}obstacles[{k}].speed: must be at most {fastest:.6g} px/s on this map with dt "
                                f"{scenario.dt:g} s (faster crosses the whole map within one tick), got {ob.speed:g}")
        if math.isfinite(obstacle_contact(start, start, 0.0, 0.0, radius, ob)):
            raise ScenarioError(f"{where}obstacles[{k}]: overlaps the robot at the start at t = 0")
        if (ob.speed == 0 or ob.period == 0) and math.isfinite(obstacle_contact(goal, goal, 0.0, 0.0, radius, ob)):
            raise ScenarioError(f"{where}obstacles[{k}]: a static obstacle over the goal")
