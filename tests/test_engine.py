"""The stepping engine: Planner's loop, re-aiming, plug-in line of sight, reproducibility, its defects."""

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import PROJECT
from maps_fixture import paper_map

from mnhs_taichi import GridMap, Planner, PlannerConfig, PlanStatus, ReferenceSight, plan
from mnhs_taichi.events import Snapshot
from mnhs_taichi.geometry import segment_blocked, validate_path
from mnhs_taichi.maps.grid import EndpointError

pytestmark = pytest.mark.usefixtures("taichi_cpu")
SMALL = PlannerConfig(population=24, generations=10)


def small_map() -> np.ndarray:
    """complex_1 at 1/10 scale: 100 x 100 px, a few rectangles."""
    return paper_map("complex_1")[::10, ::10].copy()


def test_step_by_step_is_run_and_plan():
    free = small_map()
    planner = Planner(free, config=SMALL, rng=5)
    snaps = []
    while not planner.done:
        snaps.append(planner.step())
    assert [s.generation for s in snaps] == list(range(10)) and all(isinstance(s, Snapshot) for s in snaps)
    with pytest.raises(RuntimeError, match="done"):
        planner.step()
    stepped = planner.result()
    ran = Planner(free, config=SMALL, rng=5).run()
    planned = plan(GridMap(free=free), config=SMALL, seed=5)
    for other in (ran, planned):
        np.testing.assert_array_equal(stepped.path, other.path)
        assert [h.best for h in stepped.history] == [h.best for h in other.history]
    assert stepped.status is PlanStatus.FOUND and validate_path(free, stepped.path)


def test_rng_takes_an_int_or_a_generator_and_refuses_a_negative_seed():
    free = small_map()
    by_int = plan(free, config=SMALL, seed=11)
    by_generator = Planner(free, config=SMALL, rng=np.random.default_rng(11)).run()
    np.testing.assert_array_equal(by_int.path, by_generator.path)
    assert by_int.seed == 11 and by_generator.seed is None
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="seed must be an integer >= 0"):
            Planner(free, config=SMALL, rng=bad)


def test_a_bool_array_map_is_accepted_and_anything_else_refused():
    free = small_map()
    np.testing.assert_array_equal(plan(free, config=SMALL).path, plan(GridMap(free=free), config=SMALL).path)
    for bad in (free.astype(np.uint8), free[0], np.zeros((0, 4), bool)):
        with pytest.raises(ValueError, match="GridMap or a non-empty 2-D bool array"):
            Planner(bad)


def test_taichi_and_reference_backends_give_the_identical_path_and_history():
    free = small_map()
    config = PlannerConfig(population=20, generations=8)
    kernel = plan(free, config=config, seed=3)
    reference = plan(free, config=config, seed=3, sight=ReferenceSight(free))
    np.testing.assert_array_equal(kernel.path, reference.path)
    assert [(h.best, h.mean, h.feasible_share) for h in kernel.history] == \
           [(h.best, h.mean, h.feasible_share) for h in reference.history]


def wall_across(path: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``free`` with a wall through the middle of the path's longest segment, two cells thick,
    across the whole map perpendicular to it (start and goal stay free)."""
    lengths = np.hypot(*np.diff(path, axis=0).T)
    k = int(np.argmax(lengths))
    mid = (path[k] + path[k + 1]) / 2
    height, width = free.shape
    blocked = free.copy()
    if abs(path[k + 1][0] - path[k][0]) >= abs(path[k + 1][1] - path[k][1]):
        col = int(mid[0])
        blocked[: height // 2 + 10, col:col + 2] = False   # a gap stays at the far end
    else:
        row = int(mid[1])
        blocked[row:row + 2, : width // 2 + 10] = False
    return blocked


def test_after_update_map_no_step_or_result_reports_a_path_the_new_grid_blocks():
    free = np.ones((120, 160), dtype=bool)
    planner = Planner(free, start=(5, 60), goal=(154, 60), config=PlannerConfig(population=30, generations=30), rng=1)
    for _ in range(5):
        before = planner.step()
    assert len(before.best_path) >= 2
    walled = wall_across(before.best_path, free)
    assert not validate_path(walled, before.best_path)
    planner.update_map(walled)
    later = [planner.step() for _ in range(10)]
    for snap in later:
        assert len(snap.best_path) == 0 or validate_path(walled, snap.best_path)
    result = planner.result()
    assert result.feasible and validate_path(walled, result.path)


def test_move_start_to_a_float_point_plans_from_it():
    free = small_map()
    planner = Planner(free, config=SMALL, rng=2)
    planner.step()
    robot = np.array([12.37, 20.81])
    assert free[int(robot[1]), int(robot[0])]
    planner.move_start(robot)
    planner.extend(5)
    result = planner.run()
    np.testing.assert_array_equal(result.path[0], robot)
    assert result.start == (12, 20) and validate_path(free, result.path)
    with pytest.raises(EndpointError, match="off the map"):
        planner.move_start((-1.0, 5.0))


class LyingSight(ReferenceSight):
    """Says that segments crossing the wall at x = 50 between rows 30 and 36 are free (a bad kernel)."""

    def _lie(self, a, b):
        a, b = np.asarray(a, np.float64).reshape(-1, 2), np.asarray(b, np.float64).reshape(-1, 2)
        crosses = (np.minimum(a[:, 0], b[:, 0]) < 50) & (np.maximum(a[:, 0], b[:, 0]) > 52)
        with np.errstate(divide="ignore", invalid="ignore"):
            y = a[:, 1] + (50 - a[:, 0]) * (b[:, 1] - a[:, 1]) / (b[:, 0] - a[:, 0])
        return crosses & (y > 30) & (y < 36)

    def pairs(self, points):
        adj = super().pairs(points)
        p = np.asarray(points, np.float64)
        n = p.shape[1]
        for i in range(n):
            for j in range(n):
                lie = self._lie(p[:, i], p[:, j])
                adj[lie, i, j] = np.hypot(*(p[lie, j] - p[lie, i]).T)
        return adj

    def segments(self, a, b):
        return super().segments(a, b) | self._lie(a, b)


def test_a_best_path_that_fails_the_float64_check_gives_way_to_the_next_feasible_one():
    free = np.ones((100, 100), dtype=bool)
    free[:85, 50:52] = False   # a wall with a gap at the bottom
    # Stopped early, while some individuals take the lie and others the gap.
    config = PlannerConfig(population=60, generations=3, seed_fraction=0.0, refine=False)
    result = plan(free, start=(5, 10), goal=(94, 10), config=config, seed=0, sight=LyingSight(free))
    lying_best = min(h.best for h in result.history)
    assert result.feasible and validate_path(free, result.path)
    assert result.length > lying_best + 10   # the EA's own best was a lie through the wall
    assert math.isclose(result.ea_length, result.length)


def test_snapshots_carry_the_generations_real_timings():
    import time

    planner = Planner(small_map(), config=SMALL)
    t0 = time.perf_counter()
    records = [planner.step().record for _ in range(SMALL.generations)]
    elapsed = time.perf_counter() - t0
    timings = planner.result().timings
    # Each stage's total is the sum of its generations' times, and together they fit in the wall time.
    for stage, field in (("kernel", "t_kernel"), ("mnhs", "t_mnhs"), ("ea", "t_ea")):
        assert timings[stage] == pytest.approx(sum(getattr(r, field) for r in records), rel=1e-12)
    assert 0 < sum(r.t_kernel + r.t_mnhs + r.t_ea for r in records) <= elapsed
    assert records[-1].t_ea < records[0].t_ea + 1.0   # the last generation breeds no next one


def test_an_unconnected_goal_is_answered_from_connectivity_before_any_generation():
    free = np.ones((60, 80), dtype=bool)
    free[:, 40:44] = False
    result = plan(free, config=PlannerConfig(generations=50))
    assert result.status is PlanStatus.NO_PATH and not result.feasible and result.history == []
    assert "start and goal are not connected" in result.notes
    # A closed diagonal corner gap also separates them (SPEC's corner rule).
    free = np.ones((40, 40), dtype=bool)
    free[np.arange(40), np.arange(40)] = False   # obstacle cells touching only at their corners
    result = plan(free, start=(0, 39), goal=(39, 0), config=PlannerConfig(generations=5))
    assert result.status is PlanStatus.NO_PATH and "start and goal are not connected" in result.notes


def test_should_stop_interrupts_the_seed_search_inside_the_stage():
    calls = []

    def stop_at_once():
        calls.append(1)
        return True

    result = plan(GridMap(free=paper_map("maze")), config=PlannerConfig(generations=50), should_stop=stop_at_once)
    assert result.status is PlanStatus.INTERRUPTED and result.history == [] and calls


def run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=PROJECT, capture_output=True, text=True, timeout=180)


def test_init_honours_debug_after_a_plain_init_and_leaves_the_environment_alone():
    done = run_python(
        "import os, json, mnhs_taichi\n"
        "before = dict(os.environ)\n"
        "mnhs_taichi.init('cpu')\n"
        "import taichi as ti\n"
        "plain = ti.lang.impl.current_cfg().debug\n"
        "mnhs_taichi.init('cpu', debug=True)\n"
        "print(json.dumps([plain, ti.lang.impl.current_cfg().debug, dict(os.environ) == before]))\n")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[false, true, true]"


def test_library_code_never_prints():
    import re

    # The command-line modules (the study's) write their results and errors; nothing else does.
    for path in (PROJECT / "mnhs_taichi").rglob("*.py"):
        if "demos" not in path.parts and path.name != "cli.py":
            assert not re.search(r"\bprint\(", path.read_text()), path


def test_the_gpu_fallback_warns_through_warnings():
    done = run_python(
        "import warnings, mnhs_taichi\n"
        "with warnings.catch_warnings(record=True) as seen:\n"
        "    warnings.simplefilter('always')\n"
        "    arch = mnhs_taichi.init('gpu')\n"
        "print(arch, [str(w.message) for w in seen])\n")
    assert done.returncode == 0, done.stderr
    line = done.stdout.strip().splitlines()[-1]
    if line.startswith(("x64", "arm64")):
        assert "running on the CPU" in line and "warning" not in done.stderr.lower()
    else:  # a real GPU: no fallback, no warning about one
        assert "running on the CPU" not in line


def test_the_package_has_no_sys_path_edits():
    for folder in ("mnhs_taichi", "kernels", "benchmarks", "tests"):
        for path in (PROJECT / folder).rglob("*.py"):
            text = path.read_text()
            assert "sys.path.insert" not in text or path.name == "test_engine.py", path


def test_segment_lie_is_really_blocked():
    # The LyingSight above lies only about segments the float64 rule blocks.
    free = np.ones((100, 100), dtype=bool)
    free[:85, 50:52] = False
    assert segment_blocked(free, (10, 33), (90, 33)) and LyingSight(free).segments([[10, 33]], [[90, 33]])[0]


def test_update_map_before_the_first_step_is_what_connectivity_answers_for():
    walled = np.ones((60, 80), dtype=bool)
    walled[:, 40:44] = False
    planner = Planner(walled, config=PlannerConfig(population=20, generations=8))
    assert not planner.reachable
    planner.update_map(np.ones((60, 80), dtype=bool))   # the wall is gone before anything ran
    assert planner.reachable
    result = planner.run()
    assert result.feasible and validate_path(np.ones((60, 80), dtype=bool), result.path)
    again = Planner(np.ones((60, 80), dtype=bool), config=PlannerConfig(generations=8))
    again.update_map(walled)
    assert again.run().notes == ["start and goal are not connected"]


def test_a_run_that_found_no_connection_goes_on_when_the_grid_opens():
    # A door shut at the start: the run answers "not connected"; opened, the same planner goes on.
    walled = np.ones((60, 80), dtype=bool)
    walled[:, 40:44] = False
    planner = Planner(walled, config=PlannerConfig(population=20, generations=6))
    first = planner.run()
    assert first.status is PlanStatus.NO_PATH and first.notes == ["start and goal are not connected"]
    opened = walled.copy()
    opened[20:30, 40:44] = True
    planner.update_map(opened)
    planner.extend(6)
    result = planner.run()
    assert result.status is PlanStatus.FOUND and validate_path(opened, result.path)
    assert "start and goal are not connected" not in result.notes
    planner.update_map(walled)   # shut again: no path, and no stale one either
    planner.extend(2)
    assert not planner.run().feasible
