"""How the robot gets a new plan: ``first()`` before t = 0, then ``again(...)`` at each re-plan.

- ``"warm"`` (ours, :class:`Warm`): the same :class:`~mnhs_taichi.engine.planner.Planner` all run
  long. It keeps its population, is handed the new grids (free, grown, clearance) with the robot as
  its start, gets the plan being driven and its :func:`detours` back as individuals (``suggest``),
  and runs ``warm_generations`` more generations; no seed search, no refinement. When nothing it
  finds holds, the blocked stretch of the plan is mended by the compiled grid search
  (``repair.py``), and the mended route goes back into the population; only when the grid has no
  way either does the robot keep its plan. After ``reseed_after`` such re-plans in a row (four times
  as many while it still has a plan to drive), one searches for a seed path as a new run would.
- ``"scratch"`` (:class:`Scratch`): a new Planner at every re-plan, seeded and refined, as for a new
  problem.
- ``"grid"`` (:class:`Grid`): the compiled 8-connected grid A* (MNHS, alpha = 1) from the robot's
  cell, its path pulled taut (``repair.taut``): what a robot stack's global planner re-run every
  cycle gives (the repeated-A* baseline).
- ``"dstar"`` (:class:`DStar`): D* Lite (``search/incremental.py``), kept all run long, from the
  robot's cell on the same grids, its path pulled taut the same way: the incremental re-planner
  robots use, the anchor.

Every plan a re-planner returns has passed the problem's exact check (``Problem.accepts``: the
static map and the zones, with the robot radius).
"""

import math

import numpy as np

from mnhs_taichi.engine.planner import Planner
from mnhs_taichi.geometry.polyline import nearest_segments
from mnhs_taichi.maps.grid import cell_centre
from mnhs_taichi.search.incremental import DStarLite
from mnhs_taichi.search.mnhs import mnhs_grid
from mnhs_taichi.sim.config import REPLANNERS, SimConfig
from mnhs_taichi.sim.repair import repair, taut
from mnhs_taichi.sim.world import Sensed


def detours(plan: np.ndarray, zone: Sensed, radius: float, most: int = SimConfig().detours) -> list:
    """Ways around the obstacle zones that ``plan`` crosses (nearest first, at most ``most``): for
    each, the plan with four waypoints added where it crosses, two on either side of the zone, so
    that MNHS on the individual's graph can take whichever side is free."""
    out = []
    if not len(zone) or len(plan) < 2:
        return out
    reaches = zone.rho + radius + np.hypot(*zone.half.T) + 2.0
    order = np.argsort(np.hypot(*(zone.centre - plan[0]).T))
    # Only zones that reach the plan's bounding box (with a margin beyond rounding) can come within
    # reach of the plan: the others are passed over below anyway.
    outside = np.maximum(np.maximum(plan.min(axis=0) - zone.centre, zone.centre - plan.max(axis=0)), 0.0)
    order = order[(np.hypot(*outside.T) < reaches + 1e-6)[order]]
    nearest, gaps = nearest_segments(plan, zone.centre[order])
    for k, i, gap in zip(order.tolist(), nearest.tolist(), gaps.tolist()):
        if len(out) == most:
            break
        reach = float(reaches[k])
        if gap >= reach:
            continue
        piece = plan[i + 1] - plan[i]
        along_piece = piece / math.sqrt(max(float(piece @ piece), 1e-12))
        normal = np.array([-along_piece[1], along_piece[0]])
        sides = [zone.centre[k] + side * reach * normal + step * reach * along_piece
                 for side in (1.0, -1.0) for step in (-1.0, 1.0)]
        out.append(np.vstack([plan[:i + 1], sides, plan[i + 1:]]))
    return out


class Replanner:
    """The problem on the static map, the planner's config (radius = the robot's) and the run's seed."""

    def __init__(self, problem, config: SimConfig, seed: int):
        self.problem, self.config, self.seed = problem, config, seed
        self.count = 0

    def first(self, should_stop=None) -> np.ndarray | None:
        result = Planner(self.problem, config=self.config.planner, rng=self.seed).run(should_stop)
        return result.path if result.feasible else None

    def again(self, problem, plan, zone: Sensed, lost: bool = False) -> np.ndarray | None:
        """A new plan on ``problem`` (the zones drawn in, the robot's position as the source; None:
        none found). ``plan``: the route being driven (or the one the robot stepped off), ``lost``:
        the robot has no plan to drive."""
        raise NotImplementedError


class Scratch(Replanner):
    def again(self, problem, plan, zone, lost=False):
        self.count += 1
        result = Planner(problem, config=self.config.planner, rng=self.seed + self.count).run()
        return result.path if result.feasible else None


class Warm(Replanner):
    def __init__(self, problem, config: SimConfig, seed: int):
        super().__init__(problem, config, seed)
        self.failures = 0
        self.planner = Planner(problem, config=config.planner, rng=seed)

    def first(self, should_stop=None):
        result = self.planner.run(should_stop)
        return result.path if result.feasible else None

    def again(self, problem, plan, zone, lost=False):
        self.count += 1
        planner, config = self.planner, self.config
        # After reseed_after re-plans in a row without a path (four times as many while the robot
        # still has a plan to drive), this one may search for a seed path on the grid when the EA
        # has none: slower, but it finds a way the population has lost.
        reseed = self.failures >= (config.reseed_after if lost else 4 * config.reseed_after)
        planner.update_map(problem.free, grown=problem.grown, clearance=problem.clearance, reseed=reseed,
                           start=problem.source)
        if not planner.reachable:
            self.failures += 1
            return None   # the zones close every way: nothing to evolve until they move
        if plan is not None:
            planner.suggest(plan, *detours(plan, zone, problem.radius, config.detours))
        planner.extend(config.warm_generations)
        while not planner.done:
            planner.step()
        result = planner.result(refine=False)
        path = result.path if result.feasible else repair(problem, plan)
        if path is not None and not result.feasible:
            planner.suggest(path)   # the population carries the mended route on
        self.failures = 0 if path is not None or reseed else self.failures + 1
        return path


class Grid(Replanner):
    def first(self, should_stop=None):
        return self._search(self.problem)

    def again(self, problem, plan, zone, lost=False):
        self.count += 1
        return self._search(problem)

    @staticmethod
    def _search(problem) -> np.ndarray | None:
        cell, goal, grown = problem.start, problem.goal, problem.grown
        if not (grown[cell[1], cell[0]] and grown[goal[1], goal[0]]):
            return None
        found = mnhs_grid(grown, cell, goal, alpha=1, connectivity=8)
        return pulled(problem, found.path) if found.found else None


class DStar(Replanner):
    def first(self, should_stop=None):
        self.search = DStarLite(self.problem.grown, self.problem.goal)
        return self.again(self.problem, None, None)

    def again(self, problem, plan, zone, lost=False):
        self.count += 1
        cells = self.search.plan(problem.grown, problem.start)
        return None if cells is None else pulled(problem, cells)


def pulled(problem, cells: np.ndarray) -> np.ndarray | None:
    """A grid route of ``cells`` (K, 2) from the robot's cell, starting at the robot's point, pulled
    taut; None unless it passes the problem's exact check (the EA's planners check their paths
    exactly; the grid searches' are checked here)."""
    centres = cell_centre(cells)
    path = taut(problem, np.vstack([problem.source, centres[1:]]) if len(cells) > 1 else np.vstack([problem.source, centres]))
    return path if problem.accepts(path) else None


def make_replanner(kind: str, problem, config: SimConfig, seed: int) -> Replanner:
    if kind not in REPLANNERS:
        raise ValueError(f"replanner must be one of {', '.join(REPLANNERS)}, got {kind!r}")
    return {"warm": Warm, "scratch": Scratch, "grid": Grid, "dstar": DStar}[kind](problem, config, seed)
