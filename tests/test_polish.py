"""The fused planner's last step (``exact/polish.py``): the exact optimum in a band round the
refined path, which may pass obstacles on their other side. Checked against the exact planner on
the whole map and the Moving AI optima."""

import json

import numpy as np
import pytest
from conftest import MOVINGAI

from mnhs_taichi import PlannerConfig, Problem, plan
from mnhs_taichi.exact.polish import band_polish
from mnhs_taichi.geometry import path_length, validate_path
from mnhs_taichi.maps.movingai import parse_map

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def posts() -> np.ndarray:
    """100 x 40, a row of 3 x 3 posts across the straight line from (2, 20) to (97, 20)."""
    free = np.ones((40, 100), dtype=bool)
    for x in range(15, 90, 12):
        free[19:22, x:x + 3] = False
    return free


def weaving(problem: Problem) -> np.ndarray:
    """A free path that passes the posts alternately above and below (the wrong class for most)."""
    points = [problem.source]
    for k, x in enumerate(range(15, 90, 12)):
        points.append([x + 1.5, 17.5 if k % 2 == 0 else 23.5])
    points.append(problem.target)
    return np.asarray(points)


def test_the_band_gives_the_whole_map_s_optimum_across_obstacles():
    free = posts()
    problem = Problem.build(free, 0.0, (2, 20), (97, 20))
    path = weaving(problem)
    assert problem.accepts(path)
    optimum = plan(free, (2, 20), (97, 20), PlannerConfig(planner="exact")).length
    polished = band_polish(problem, path, problem.accepts, 16.0)
    assert validate_path(free, polished) and np.array_equal(polished[[0, -1]], path[[0, -1]])
    assert path_length(polished) == pytest.approx(optimum, rel=1e-6)
    assert path_length(polished) < path_length(path) - 1.0


def test_what_the_band_keeps_or_refuses():
    free = posts()
    problem = Problem.build(free, 0.0, (2, 20), (97, 20))
    path = weaving(problem)
    assert np.array_equal(band_polish(problem, path, problem.accepts, 0.0), path)      # off
    assert np.array_equal(band_polish(problem, path, lambda p: False, 16.0), path)     # refused by the check
    off_lattice = path.copy()
    off_lattice[0] += 0.2
    assert np.array_equal(band_polish(problem, off_lattice, problem.accepts, 16.0), off_lattice)
    # A robot radius: the band is cut from the grown grid, and the check keeps the clearance.
    wide = Problem.build(free, 1.5, (2, 20), (97, 20))
    polished = band_polish(wide, path, wide.accepts, 16.0)
    assert wide.accepts(polished)


@pytest.mark.slow
def test_the_default_planner_reaches_the_optimum_of_a_class_the_seed_missed():
    """random512-10-0 row 167: the seed's class is 0.25 % above the optimum; polished, the default
    planner's path is the optimum to 1e-6, and without the polish it is not."""
    row = next(r for r in json.loads((MOVINGAI / "exact_optima.json").read_text())
               if r["map"] == "random512-10-0.map" and r["scen_index"] == 167)
    grid_map = parse_map(MOVINGAI / row["map"])
    polished = plan(grid_map, tuple(row["start"]), tuple(row["goal"]))
    plain = plan(grid_map, tuple(row["start"]), tuple(row["goal"]), PlannerConfig(polish=0.0))
    assert polished.feasible and validate_path(grid_map, polished.path)
    assert polished.length == pytest.approx(row["exact"], rel=1e-6)
    assert plain.length > row["exact"] * 1.001
