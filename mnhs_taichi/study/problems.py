"""The study's problems: map families, each a few (map, start, goal) problems from ``maps/``, and
the exact optimum of every problem, computed once by the exact planner and cached.

A family name (``paper``, ``maze``, ``room``, ``random``, ``street``) picks its problems; a map
name (``complex_1``, ``8room_000``...) picks that map's problems; a path to a map file is a problem
of its own (family ``custom``, the planner's default start and goal).
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from mnhs_taichi.output.files import write_atomic
from mnhs_taichi.maps import MAPS, GridMap, load_map


@dataclass(frozen=True)
class Case:
    """One planning problem: ``map_file`` with ``start`` and ``goal`` cells (None: the defaults)."""

    family: str
    map_file: Path
    start: tuple[int, int] | None = None
    goal: tuple[int, int] | None = None

    @property
    def name(self) -> str:
        """``map`` or ``map@sx,sy-gx,gy``: unique within a study."""
        if self.start is None and self.goal is None:
            return self.map_file.stem
        return f"{self.map_file.stem}@{_cell(self.start)}-{_cell(self.goal)}"

    def key(self) -> str:
        """The optimum cache's key: the map file's content hash with the endpoints."""
        digest = hashlib.sha256(self.map_file.read_bytes()).hexdigest()[:16]
        return f"{digest}:{_cell(self.start)}:{_cell(self.goal)}"


def _cell(cell) -> str:
    return "default" if cell is None else f"{cell[0]},{cell[1]}"


def _movingai(family: str, name: str, start, goal) -> Case:
    folder = MAPS if name.startswith("Berlin") else MAPS / "movingai"
    return Case(family, folder / f"{name}.map", start, goal)


# One problem a family: short enough that a default study (every family, 5 seeds, 24 trials)
# finishes within 30 minutes on two cores (25 min 15 s measured). The Moving AI problems are rows
# of the benchmark's exact_optima.json (scen index in the comment).
FAMILIES: dict[str, tuple[Case, ...]] = {
    "paper": (Case("paper", MAPS / "complex_1.png"),),                          # figure 6
    "maze": (Case("maze", MAPS / "maze.png"),),                                 # 14 x 14 cells
    "room": (_movingai("room", "8room_000", (55, 5), (36, 65)),),                  # scen 194
    "random": (_movingai("random", "random512-10-0", (340, 283), (333, 217)),),    # scen 167
    "street": (_movingai("street", "Berlin_0_256", (106, 165), (145, 27)),),       # scen 465
}

# Other problems a --maps name can pick (not in the default study).
EXTRA: tuple[Case, ...] = (
    Case("paper", MAPS / "one_obstacle.png"),
    Case("paper", MAPS / "complex_2.png"),
    Case("paper", MAPS / "figure1_maze.png"),
    _movingai("maze", "maze512-4-0", (229, 343), (188, 326)),                      # scen 195
    _movingai("room", "32room_000", (173, 448), (226, 465)),                       # scen 190
    _movingai("random", "random512-25-0", (57, 51), (104, 8)),                     # scen 184
    _movingai("street", "Berlin_0_256", (88, 200), (106, 232)),                    # scen 93
)


class ProblemError(ValueError):
    """A --maps name that is no family, no known map and no map file."""


def select(names: list[str] | None) -> list[Case]:
    """The problems ``names`` pick (every family when None or empty), each once, in order."""
    if not names:
        return [p for family in FAMILIES.values() for p in family]
    known = [p for family in FAMILIES.values() for p in family] + list(EXTRA)
    chosen: list[Case] = []
    for name in names:
        if name in FAMILIES:
            picked = list(FAMILIES[name])
        else:
            picked = [p for p in known if p.map_file.stem == Path(name).stem and Path(name).suffix in ("", p.map_file.suffix)]
            if not picked and Path(name).is_file():
                picked = [Case("custom", Path(name).resolve())]
        if not picked:
            raise ProblemError(f"--maps: {name!r} is no family ({', '.join(FAMILIES)}), no study map and no map file")
        chosen += [p for p in picked if p not in chosen]
    return chosen


class Maps:
    """Each map file loaded once per process."""

    def __init__(self):
        self._loaded: dict[Path, GridMap] = {}

    def __call__(self, path: Path) -> GridMap:
        if path not in self._loaded:
            self._loaded[path] = load_map(path)
        return self._loaded[path]


def optima(problems: list[Case], cache: Path, maps: Maps, progress=None) -> dict[str, float]:
    """The exact optimum (px) of every problem, by ``problem.name``; read from ``cache`` (a JSON
    file keyed by :meth:`Case.key`) where it is there, else computed by the exact planner and
    added to the file (written whole, then renamed, so concurrent studies never corrupt it)."""
    from mnhs_taichi import PlannerConfig, plan

    try:
        known = json.loads(cache.read_text()) if cache.exists() else {}
    except (OSError, ValueError):   # unreadable: computed again, and the file written anew
        known = {}
    if not isinstance(known, dict):
        known = {}
    found: dict[str, float] = {}
    for problem in problems:
        key = problem.key()
        if key not in known:
            result = plan(maps(problem.map_file), problem.start, problem.goal, PlannerConfig(planner="exact"))
            if not result.feasible:
                raise ProblemError(f"{problem.name}: no path from start to goal")
            known[key] = result.length
        found[problem.name] = known[key]
        if progress is not None:
            progress(problem)
    cache.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(cache, json.dumps(known, indent=1, sort_keys=True))
    return found
