"""Long routes (issue 12): MNHS on a batch of graphs against the one-graph search, the leg-wise EA's
cuts, its work per generation, its corners, and the default planner holding a maze route in legs."""

import math
from itertools import pairwise

import numpy as np
import pytest
from conftest import MOVINGAI, exact_optimum
from references import random_graphs

from mnhs_taichi import PlannerConfig, load_map, plan
from mnhs_taichi.config import make_rng
from mnhs_taichi.engine.fitness import Scorer
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.engine.legs import LEG, Corners, Legs, leg_cuts
from mnhs_taichi.search.mnhs import mnhs_graph
from mnhs_taichi.search.batch import gaps, mnhs_batch
from mnhs_taichi.engine.planner import Planner
from mnhs_taichi.maps.grid import without_holes


@pytest.mark.parametrize("alpha", [1, 2, 3])
@pytest.mark.parametrize("stop", ["optimal", "first"])
def test_the_batched_search_is_mnhs_graph_on_every_graph(alpha, stop):
    weights, points = random_graphs(np.random.default_rng(alpha), 400, 9, 0.6)
    found = mnhs_batch(weights, points, 0, 8, alpha=alpha, stop=stop)
    for b in range(len(weights)):
        one = mnhs_graph(weights[b], points[b], 0, 8, alpha=alpha, stop=stop)
        assert found.cost[b] == one.cost or (math.isinf(found.cost[b]) and math.isinf(one.cost))
        np.testing.assert_array_equal(found.path(b), one.path)   # real-valued lengths: no ties
    assert 0.2 < found.found.mean() < 0.9    # both kinds of graph were tested


def reachable(finite: np.ndarray, start: int) -> set[int]:
    seen, todo = {start}, [start]
    while todo:
        i = todo.pop()
        for j in np.flatnonzero(finite[i]):
            if int(j) not in seen:
                seen.add(int(j))
                todo.append(int(j))
    return seen


def test_the_gaps_are_the_distance_between_what_the_source_reaches_and_what_reaches_the_goal():
    weights, points = random_graphs(np.random.default_rng(7), 200, 8, 0.75)
    found = mnhs_batch(weights, points, 0, 7, alpha=1)
    mine = gaps(weights, points, found)
    scorer = Scorer(alpha=2, stop="optimal")
    for b in range(len(weights)):
        near, far = reachable(np.isfinite(weights[b]), 0), reachable(np.isfinite(weights[b]).T, 7)
        expected = 0.0 if 7 in near else min(math.dist(points[b, i], points[b, j]) for i in near for j in far)
        assert mine[b] == pytest.approx(expected, abs=1e-9)
        assert scorer(weights[b], points[b])[2] == pytest.approx(expected, abs=1e-9)
    assert (mine[~found.found] > 0).all() and (mine[found.found] == 0).all()


def test_the_cuts_move_so_that_every_waypoint_is_an_anchor_once_in_leg_generations():
    beta = 50
    counts = np.zeros(beta + 2, dtype=int)
    for generation in range(LEG):
        cuts = leg_cuts(beta, generation)
        assert cuts[0] == 0 and cuts[-1] == beta + 1 and (np.diff(cuts) <= LEG).all()
        counts[cuts] += 1
    assert (counts[1:-1] == 1).all() and counts[0] == counts[-1] == LEG


class CountingSight:
    """Everything visible; counts the vertex pairs handed to the kernel."""

    def __init__(self, free):
        self.free = free
        self.pairs_checked = 0

    def pairs(self, points):
        count, n = points.shape[:2]
        self.pairs_checked += count * n * (n - 1) // 2
        d = np.hypot(*(points[:, :, None] - points[:, None]).transpose(3, 0, 1, 2))
        return d.astype(np.float32)


@pytest.mark.parametrize("turns", [40, 80, 160])
def test_the_work_per_generation_grows_with_the_route_not_with_beta_squared(turns):
    free = np.ones((100, 400), dtype=bool)
    checked = {}
    for k in (turns, 2 * turns):
        x = np.linspace(1, 399, k + 2)
        route = np.stack([x, 50 + 20 * np.sin(x / 7)], axis=1)
        sight = CountingSight(free)
        legs = Legs(route, k, free, PlannerConfig(), make_rng(0)[0], generations=4)
        for _ in range(4):
            legs.step(sight, 1, "optimal", lambda: 0.0)
        checked[k] = sight.pairs_checked
    assert 1.8 < checked[2 * turns] / checked[turns] < 2.2    # beta^2 would be 4


def test_the_best_route_of_the_leg_wise_ea_never_gets_longer(taichi_cpu):
    m = load_map(MOVINGAI / "maze512-4-0.map")
    row = exact_optimum("maze512-4-0.map", 195)
    # stall 0: every generation, though the maze has no holes (there the first with a path ends a run)
    result = plan(m, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(refine=False, stall=0), seed=1)
    best = [record.best for record in result.history]
    assert len(best) == 20    # a fifth of the paper's 100 generations
    assert all(b <= a + 1e-9 for a, b in pairwise(best))
    assert best[-1] < best[0]    # and the EA made it shorter
    assert validate_path(m.free, result.path)


def test_every_corner_the_ea_snaps_to_is_a_convex_corner_nearest_to_the_point():
    rng = np.random.default_rng(3)
    free = rng.random((40, 50)) > 0.2
    corners = Corners(free)
    lattice = []
    for y in range(1, 40):
        for x in range(1, 50):
            quad = [free[y - 1, x - 1], free[y - 1, x], free[y, x - 1], free[y, x]]
            if quad.count(False) == 1:
                lattice.append((x, y))
    lattice = np.array(lattice, dtype=np.float64)
    points = rng.uniform(1, 39, (300, 2))
    snapped = corners.snap(points)
    corner = np.rint(snapped)
    assert {tuple(c) for c in corner} <= {tuple(c) for c in lattice}
    # Offset into the free cell diagonally opposite the blocked one: the point is in a free cell.
    assert free[snapped[:, 1].astype(int), snapped[:, 0].astype(int)].all()
    # The nearest to the lattice point the query rounds to (OpenCV's 5x5 mask: within 2 %).
    query = np.clip(np.rint(points), 1, [49, 39])
    nearest = np.min(np.hypot(*(query[:, None] - lattice[None]).transpose(2, 0, 1)), axis=1)
    assert np.all(np.hypot(*(corner - query).T) <= nearest * 1.02 + 1e-9)


def test_a_maze_route_longer_than_beta_max_is_held_by_the_ea_in_legs_never_a_fallback(taichi_cpu):
    m = load_map(MOVINGAI / "maze512-4-0.map")
    row = exact_optimum("maze512-4-0.map", 584)
    result = plan(m, tuple(row["start"]), tuple(row["goal"]), seed=0)
    assert result.feasible and validate_path(m.free, result.path)
    assert result.beta > PlannerConfig().beta_max     # the route needs more than one graph holds
    assert any("evolved in legs" in note for note in result.notes)
    assert not any("fallback" in note or "seed path, refined" in note for note in result.notes)
    assert math.isfinite(result.ea_length)            # an EA path passed the float64 check
    # Never shorter than the independent exact optimum (no corner cut), within 0.1 % of it.
    assert row["exact"] * (1 - 1e-9) <= path_length(result.path) <= row["exact"] * 1.001


def test_on_a_map_without_holes_the_first_generation_with_a_path_is_the_last(taichi_cpu):
    # One homotopy class: the polish pulls any path to the optimum, so the EA stops once it holds one.
    m = load_map(MOVINGAI / "maze512-1-0.map")
    row = exact_optimum("maze512-1-0.map", 1196)
    result = plan(m, tuple(row["start"]), tuple(row["goal"]), seed=0)
    assert len(result.history) == 1 and math.isfinite(result.history[0].best)
    assert any(note.startswith("stopped at generation 1: the map has no holes") for note in result.notes)
    assert result.length == pytest.approx(row["exact"], rel=1e-6)
    assert validate_path(m.free, result.path)
    free = m.free.copy()   # a wall cell between two corridors opened: a loop round a piece of wall
    for y, x in np.argwhere(~free[1:-1, 1:-1]) + 1:
        if free[y, x - 1] and free[y, x + 1]:
            free[y, x] = True
            if not without_holes(free):
                break
            free[y, x] = False
    assert not without_holes(free)
    held = plan(free, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(generations=10), seed=0)
    assert len(held.history) == 2 and not any("no holes" in note for note in held.notes)


def test_suggest_needs_one_graph_per_individual(taichi_cpu):
    m = load_map(MOVINGAI / "maze512-4-0.map")
    row = exact_optimum("maze512-4-0.map", 389)
    planner = Planner(m, tuple(row["start"]), tuple(row["goal"]))
    planner.step()
    with pytest.raises(RuntimeError, match="leg by leg"):
        planner.suggest(np.array([planner.source, planner.target]))


def test_refine_returns_only_a_path_the_float64_check_accepts(taichi_cpu):
    # A real EA path on 8room_000 (scenario 1939, seed 0) whose refinement once produced a corner cut
    # that grazes an obstacle corner to within rounding: a piece of a free segment that fails the
    # float64 check. With the check handed in, refine returns the latest round that passes it.
    from mnhs_taichi.engine.refine import refine
    from mnhs_taichi.sight import TaichiSight

    m = load_map(MOVINGAI / "8room_000.map")
    path = np.load(MOVINGAI.parent / "refine_grazing_8room_1939.npy")
    assert validate_path(m.free, path)
    tight = refine(TaichiSight(m.free), path, accept=lambda candidate: validate_path(m.free, candidate))
    assert validate_path(m.free, tight)
    np.testing.assert_array_equal(tight[[0, -1]], path[[0, -1]])
    # Pulled taut, never through a corner: shorter than the EA's path, no shorter than the exact optimum.
    exact = exact_optimum("8room_000.map", 1939)["exact"]
    assert exact * (1 - 1e-6) <= path_length(tight) < path_length(path) - 1.0


def _breed_leg_by_leg(legs: Legs, cuts, orders) -> None:
    """The leg-wise breeding one leg at a time with the paper's operators as ``ea.py`` has them: the
    reference that ``Legs._breed`` (all legs of one length at once) must equal to the last bit."""
    from mnhs_taichi.engine import ea
    from mnhs_taichi.engine.legs import SNAP

    shrink = 1.0 - legs.generation / max(legs.generations, 1)
    breeding = ea.Breeding(size=legs.size, elite=legs.elite, crossover=legs.config.crossover)
    best = legs.points[0]
    for (lo, hi), order in zip(pairwise(cuts), orders):
        if hi - lo < 2:
            continue
        inner = legs.points[:, lo + 1:hi]
        sigma = legs.config.mutation * 2 * np.hypot(*np.diff(best[lo:hi + 1], axis=0).T).sum() * shrink
        ranks = np.empty(legs.size)
        ranks[order] = np.arange(1, legs.size + 1)
        parents = ea.stochastic_universal(ea.rank_scaling(ranks, breeding.n_parents), breeding.n_parents, legs.rng)
        pairs = breeding.n_crossover
        crossed = ea.scattered_crossover(inner[parents[0:2 * pairs:2]], inner[parents[1:2 * pairs:2]], legs.rng)
        chosen = inner[parents[2 * pairs:]]
        mutants = ea.gaussian_mutation(chosen, np.array([sigma, sigma]), legs.rng)
        snap = (mutants != chosen).any(axis=-1) & (legs.rng.random(mutants.shape[:2]) < SNAP)
        mutants[snap] = legs.corners.snap(mutants[snap])
        children = legs.frame.clamp(np.concatenate([crossed, mutants]))
        legs.points[:, lo + 1:hi] = np.concatenate([inner[order[:breeding.elite]], children])


@pytest.mark.parametrize(("beta", "generation"), [(61, 0), (45, 3), (9, 7)])
def test_breeding_all_legs_at_once_is_breeding_them_one_by_one(beta, generation):
    import copy

    free = np.ones((80, 120), dtype=bool)
    free[20:60, 50:56] = False
    route = np.array([[5.5, 40.5], [50.0, 15.0], [57.0, 15.0], [114.5, 40.5]])
    legs = Legs(route, beta, free, PlannerConfig(), np.random.default_rng(4), generations=20)
    legs.generation = generation
    cuts = leg_cuts(beta, generation)
    rng = np.random.default_rng(generation)
    orders = [rng.permutation(legs.size) for _ in range(len(cuts) - 1)]
    reference = copy.deepcopy(legs)
    legs._breed(cuts, orders)
    _breed_leg_by_leg(reference, cuts, orders)
    assert np.array_equal(legs.points, reference.points)
    assert legs.rng.random() == reference.rng.random()   # the same draws, in the same order
