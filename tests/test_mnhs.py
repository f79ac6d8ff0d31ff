"""MNHS against an independent Dijkstra, the Moving AI optima and the paper's figure 1."""

import math

import numpy as np
import pytest
from conftest import movingai_tolerance, random_grid
from references import dijkstra, grid_dijkstra, octile_dijkstra, random_graphs

from mnhs_taichi.demos import figure1
from mnhs_taichi.maps import load_map
from mnhs_taichi.search.mnhs import SearchStatus, mnhs_graph, mnhs_grid
from mnhs_taichi.maps.movingai import read_scenarios


def random_graph(rng, directed=False):
    """One graph of 2 to 15 points, some edges stretched up to 3 x their length."""
    weights, points = random_graphs(rng, 1, int(rng.integers(2, 16)), rng.uniform(0.1, 0.7), directed, stretch=3.0)
    return weights[0], points[0]


def path_cost(adj, path) -> float:
    return float(sum(adj[a, b] for a, b in zip(path[:-1], path[1:])))


@pytest.mark.parametrize("alpha", [1, 2, 3, 5])
@pytest.mark.parametrize("directed", [False, True])
def test_graph_costs_equal_dijkstra(alpha, directed):
    rng = np.random.default_rng(alpha * 10 + directed)
    unreachable = 0
    for _ in range(150):
        adj, coords = random_graph(rng, directed)
        target = len(adj) - 1
        expected = dijkstra(adj, 0)[target]
        result = mnhs_graph(adj, coords, 0, target, alpha=alpha)
        if math.isinf(expected):
            unreachable += 1
            assert result.status is SearchStatus.NO_PATH and math.isinf(result.cost) and len(result.path) == 0
        else:
            assert result.found and math.isclose(result.cost, expected, rel_tol=1e-12, abs_tol=1e-9)
            assert result.path[0] == 0 and result.path[-1] == target
            assert math.isclose(path_cost(adj, result.path), result.cost, rel_tol=1e-12, abs_tol=1e-9)
    assert 5 < unreachable < 140


@pytest.mark.parametrize("alpha", [2, 3, 5])
def test_stop_first_gives_a_valid_path_never_shorter_than_optimal(alpha):
    rng = np.random.default_rng(99 + alpha)
    longer = 0
    for _ in range(200):
        adj, coords = random_graph(rng)
        best = dijkstra(adj, 0)[-1]
        result = mnhs_graph(adj, coords, 0, len(adj) - 1, alpha=alpha, stop="first")
        if math.isinf(best):
            assert not result.found
            continue
        assert result.found
        assert math.isclose(path_cost(adj, result.path), result.cost, rel_tol=1e-12)
        assert result.cost >= best - 1e-9
        longer += result.cost > best + 1e-9
    assert longer > 0, "the literal step-6 stop should sometimes return a longer path"


def test_discovery_order_starts_at_the_source_and_is_unique():
    rng = np.random.default_rng(5)
    adj, coords = random_graph(rng)
    result = mnhs_graph(adj, coords, 0, len(adj) - 1, alpha=3)
    assert result.order[0] == 0
    assert len(set(result.order.tolist())) == len(result.order)


def stated_discovery_order(free: np.ndarray, start, goal, alpha: int) -> list:
    """MNHS by its stated rule, written plainly (sets and a sort, no code of the package): each step
    ranks the open nodes by f = g + h (h the squared distance), ties to the larger g, then to the
    earlier opened; neuron 1 takes the first, neuron k the first of band k of [fmin, fmax] cut into
    alpha equal bands (skipping empty ones); only neuron 1 ends the search at the goal; the taken
    nodes are expanded in neuron order, each neighbour generated right, left, down, up, and opened
    (or re-opened) when its g improves. Returns the cells (x, y) in the order first discovered."""
    height, width = free.shape
    g, opened, open_set, closed, order, count = {start: 0}, {start: 0}, {start}, set(), [start], 1

    def f(n):
        return g[n] + (n[0] - goal[0]) ** 2 + (n[1] - goal[1]) ** 2

    while open_set:
        ranked = sorted(open_set, key=lambda n: (f(n), -g[n], opened[n]))
        if ranked[0] == goal:
            return order
        taken, fmin, fmax = [ranked[0]], f(ranked[0]), f(ranked[-1])
        for k in range(1, alpha if fmax > fmin else 1):
            lo, hi = fmin + k * (fmax - fmin) / alpha, fmin + (k + 1) * (fmax - fmin) / alpha
            band = [n for n in ranked if f(n) >= lo and (k == alpha - 1 or f(n) < hi)]
            if band and band[0] != goal:
                taken.append(band[0])
        open_set.difference_update(taken)
        closed.update(taken)
        for node in taken:
            if node not in closed:
                continue   # re-opened by an earlier neuron of this step
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                nb = (node[0] + dx, node[1] + dy)
                if not (0 <= nb[0] < width and 0 <= nb[1] < height and free[nb[1], nb[0]]):
                    continue
                if g[node] + 1 >= g.get(nb, math.inf):
                    continue
                if nb not in g:
                    order.append(nb)
                g[nb], opened[nb] = g[node] + 1, count
                count += 1
                closed.discard(nb)
                open_set.add(nb)
    return order


def test_figure1_discovers_by_the_stated_rule_the_goal_45th_against_the_paper_s_41():
    from conftest import PROJECT

    free = figure1.maze()
    goal = (free.shape[1] - 1, free.shape[0] - 1)
    for alpha, goal_number in ((2, 45), (1, 54), (3, 54)):
        result = figure1.solve(alpha=alpha)
        assert result.found and result.cost == 17   # the paper's path length
        assert [tuple(c) for c in result.order.tolist()] == stated_discovery_order(free, (0, 0), goal, alpha)
        assert figure1.discovery_grid(result, free.shape)[-1, -1] == goal_number
    # The paper's figure numbers the goal 41: the difference is documented with its reasons.
    assert figure1.PAPER_GOAL_NUMBER == 41
    assert "The goal is discovered 45th against the paper's 41." in (PROJECT / "docs" / "how-it-works.md").read_text()
    cells = figure1.solve(alpha=2).path   # a 4-connected walk over free cells
    assert (np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1).all() and free[cells[:, 1], cells[:, 0]].all()


def test_grid_unreachable_goal_and_bad_arguments():
    free = np.ones((5, 7), dtype=bool)
    free[:, 3] = False
    result = mnhs_grid(free, (0, 0), (6, 4))
    assert result.status is SearchStatus.NO_PATH and math.isinf(result.cost) and result.path.shape == (0, 2)
    with pytest.raises(ValueError, match="not a free cell"):
        mnhs_grid(free, (3, 0), (6, 4))
    with pytest.raises(ValueError, match="alpha"):
        mnhs_grid(free, (0, 0), (2, 4), alpha=0)
    with pytest.raises(ValueError, match="connectivity"):
        mnhs_grid(free, (0, 0), (2, 4), connectivity=6)


@pytest.mark.parametrize("alpha", [1, 2, 3])
def test_grid_costs_equal_dijkstra_on_noise_maps(alpha):
    rng = np.random.default_rng(alpha)
    for _ in range(25):
        free = random_grid(rng, (int(rng.integers(3, 25)), int(rng.integers(3, 25))), rng.uniform(0, 0.4))
        cells = np.stack(np.nonzero(free)[::-1], axis=1)
        if len(cells) < 2:
            continue
        start, goal = (tuple(int(v) for v in cells[k]) for k in rng.integers(0, len(cells), 2))
        expected = octile_dijkstra(free, start, goal)
        result = mnhs_grid(free, start, goal, alpha=alpha)
        assert result.cost == pytest.approx(expected, abs=1e-9) if math.isfinite(expected) else not result.found
        four = mnhs_grid(free, start, goal, alpha=alpha, connectivity=4)
        assert four.cost >= result.cost - 1e-9


def sixteen_dijkstra(free: np.ndarray, start, goal) -> float:
    """Dijkstra for 16 connectivity: a move is allowed when its segment between cell centres,
    sampled densely, enters only free cells (a diagonal: both orthogonal neighbours free)."""
    moves = [(dx, dy) for dx in range(-2, 3) for dy in range(-2, 3)
             if (dx or dy) and math.gcd(abs(dx), abs(dy)) == 1]

    def clear(x, y, dx, dy):
        if abs(dx) == abs(dy):
            return free[y, x + dx] and free[y + dy, x]
        return all(free[int(y + 0.5 + t * dy), int(x + 0.5 + t * dx)] for t in np.linspace(0, 1, 401)[1:-1])

    return grid_dijkstra(free, start, goal, moves, clear)


def test_sixteen_connected_grid_costs_equal_dijkstra_on_noise_maps():
    rng = np.random.default_rng(16)
    shorter = 0
    for _ in range(25):
        free = random_grid(rng, (int(rng.integers(3, 20)), int(rng.integers(3, 20))), rng.uniform(0, 0.35))
        cells = np.stack(np.nonzero(free)[::-1], axis=1)
        if len(cells) < 2:
            continue
        start, goal = (tuple(int(v) for v in cells[k]) for k in rng.integers(0, len(cells), 2))
        expected = sixteen_dijkstra(free, start, goal)
        result = mnhs_grid(free, start, goal, alpha=1, connectivity=16)
        assert result.cost == pytest.approx(expected, abs=1e-9) if math.isfinite(expected) else not result.found
        eight = mnhs_grid(free, start, goal, alpha=1)
        assert result.cost <= eight.cost + 1e-9
        shorter += result.cost < eight.cost - 1e-9
    assert shorter > 0
    with pytest.raises(ValueError, match="one neuron"):
        mnhs_grid(np.ones((3, 3), bool), (0, 0), (2, 2), alpha=2, connectivity=16)


MOVINGAI_MAPS = ["den312d", "Berlin_0_256", "maze512-1-0", "maze512-4-0", "random512-10-0",
                 "random512-25-0", "8room_000", "32room_000"]


@pytest.mark.parametrize("name", MOVINGAI_MAPS)
def test_grid_costs_equal_the_published_moving_ai_optima(movingai, name):
    grid = load_map(movingai / f"{name}.map").free
    problems = read_scenarios(movingai / f"{name}.map.scen")
    rng = np.random.default_rng(len(name))
    picks = sorted(set(rng.choice(len(problems), 4, replace=False).tolist()) | {len(problems) - 1})
    for k in picks:
        p = problems[k]
        result = mnhs_grid(grid, p.start, p.goal, alpha=1)
        assert abs(result.cost - p.optimal) <= movingai_tolerance(p.optimal), (name, k)
    p = problems[picks[len(picks) // 2]]
    two = mnhs_grid(grid, p.start, p.goal, alpha=2)
    assert abs(two.cost - p.optimal) <= movingai_tolerance(p.optimal)


@pytest.mark.parametrize("connectivity,heuristic", [(8, "euclidean"), (4, "euclidean"), (8, "squared")])
def test_the_compiled_and_the_specialised_a_star_are_the_general_core(taichi_cpu, connectivity, heuristic):
    # The general core is the reference: the same cost, expansions, discovery order and trace.
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(6):
        free = rng.random((40, 50)) >= 0.3
        free[0, 0] = free[-1, -1] = True
        reference = mnhs_grid(free, (0, 0), (49, 39), alpha=1, connectivity=connectivity, heuristic=heuristic,
                              record=True, core="general")
        for core in ("compiled", "python"):
            fast = mnhs_grid(free, (0, 0), (49, 39), alpha=1, connectivity=connectivity, heuristic=heuristic,
                             record=True, core=core)
            assert fast.status == reference.status and fast.cost == reference.cost
            assert fast.expanded == reference.expanded and np.array_equal(fast.path, reference.path)
            assert np.array_equal(fast.order, reference.order) and np.array_equal(fast.trace, reference.trace)
        found += reference.status is SearchStatus.FOUND
    assert found >= 2


@pytest.mark.parametrize("alpha", [2, 3, 5])
@pytest.mark.parametrize("connectivity,heuristic,stop", [
    (8, "euclidean", "optimal"), (4, "euclidean", "first"), (8, "squared", "optimal"), (4, "squared", "first")])
def test_the_compiled_mnhs_is_the_general_core(taichi_cpu, alpha, connectivity, heuristic, stop):
    # Several neurons: the kernel's block list against the core's sorted list, step for step.
    rng = np.random.default_rng(alpha * 10 + connectivity)
    found = 0
    for _ in range(8):
        height, width = rng.integers(4, 45, size=2)
        free = rng.random((height, width)) >= rng.uniform(0.1, 0.4)
        free[0, 0] = free[-1, -1] = True
        goal = (int(width) - 1, int(height) - 1)
        one, two = (mnhs_grid(free, (0, 0), goal, alpha=alpha, connectivity=connectivity, heuristic=heuristic,
                              stop=stop, record=True, core=core) for core in ("compiled", "general"))
        assert one.status == two.status and one.cost == two.cost and one.expanded == two.expanded
        assert np.array_equal(one.path, two.path) and np.array_equal(one.order, two.order)
        assert np.array_equal(one.trace, two.trace)
        found += two.status is SearchStatus.FOUND
    assert found >= 3


def test_the_compiled_mnhs_grows_its_blocks_runs_in_slices_and_is_a_moving_ai_optimum(taichi_cpu, movingai,
                                                                                       monkeypatch):
    from kernels import bands

    from mnhs_taichi.search import compiled

    statuses, search_slice = [], bands.mnhs_slice

    def counting(*args, **kwargs):
        statuses.append(search_slice(*args, **kwargs))
        return statuses[-1]

    grid = load_map(movingai / "random512-10-0.map").free
    problem = max(read_scenarios(movingai / "random512-10-0.map.scen"), key=lambda p: p.optimal)
    monkeypatch.setattr(compiled, "SLICE", 4096)
    monkeypatch.setattr(bands, "mnhs_slice", counting)
    one = mnhs_grid(grid, problem.start, problem.goal, alpha=2, core="compiled")
    two = mnhs_grid(grid, problem.start, problem.goal, alpha=2, core="general")
    assert bands.GROW in statuses and bands.PAUSED in statuses and statuses[-1] == bands.FOUND
    assert one.cost == two.cost and one.expanded == two.expanded > 20_000
    assert np.array_equal(one.path, two.path) and np.array_equal(one.order, two.order)
    assert abs(one.cost - problem.optimal) <= movingai_tolerance(problem.optimal)


def test_the_compiled_a_star_is_the_python_loop_16_connected_and_on_a_large_maze(taichi_cpu, movingai):
    # 16-connected (the seed search's moves) has no general-core twin: the Python loop is the reference.
    rng = np.random.default_rng(8)
    for _ in range(4):
        free = rng.random((50, 60)) >= 0.25
        free[0, 0] = free[-1, -1] = True
        one, two = (mnhs_grid(free, (0, 0), (59, 49), alpha=1, connectivity=16, record=True, core=core)
                    for core in ("compiled", "python"))
        assert one.cost == two.cost and one.expanded == two.expanded and np.array_equal(one.trace, two.trace)
    maze = load_map(movingai / "maze512-1-0.map").free
    ys, xs = np.nonzero(maze)
    start, goal = (int(xs[0]), int(ys[0])), (int(xs[-1]), int(ys[-1]))
    one, two = (mnhs_grid(maze, start, goal, alpha=1, core=core) for core in ("compiled", "python"))
    # > 100,000 expansions: the heap grows, the search runs in several slices.
    assert one.expanded == two.expanded > 100_000 and one.cost == two.cost
    assert np.array_equal(one.path, two.path) and np.array_equal(one.order, two.order)


@pytest.mark.parametrize("alpha", [1, 2])
def test_an_interrupt_reaches_the_compiled_search_between_slices(taichi_cpu, movingai, alpha, monkeypatch):
    from mnhs_taichi.search import compiled
    from mnhs_taichi.search.core import SearchInterrupted

    maze = load_map(movingai / "maze512-1-0.map").free
    ys, xs = np.nonzero(maze)
    ends = (int(xs[0]), int(ys[0])), (int(xs[-1]), int(ys[-1]))
    polls = []
    with pytest.raises(SearchInterrupted):
        mnhs_grid(maze, *ends, alpha=alpha, core="compiled", interrupt=lambda: polls.append(1) or True)
    assert len(polls) == 1   # the poll before the first expansion
    monkeypatch.setattr(compiled, "SLICE", 1024)
    with pytest.raises(SearchInterrupted):   # the third poll: after the second slice
        mnhs_grid(maze, *ends, alpha=alpha, core="compiled",
                  interrupt=lambda: polls.append(2) or polls.count(2) == 3)
    assert polls.count(2) == 3
