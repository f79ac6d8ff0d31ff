"""What a run hands the user besides the recording: a PNG (``--png``, ``PlanResult.to_png``), path
files with a stated precision and poses facing along the path, default file names that keep runs
apart, numpy maps and the example maps from any folder."""

import json
import math
import os

import cv2
import numpy as np
import pytest
import yaml
from cli import block_image, run_app
from conftest import PROJECT

from mnhs_taichi import MapError, PlannerConfig, load_map, plan
from mnhs_taichi.maps import example
from mnhs_taichi.output.pathfile import DECIMALS, headings

RED = (30, 60, 255)   # the reported path, BGR


def test_to_png_draws_the_path_from_start_to_goal(tmp_path, taichi_cpu):
    free = block_image() >= 128
    result = plan(free, (10, 100), (230, 100), PlannerConfig(generations=5, population=20))
    out = result.to_png(tmp_path / "run.png", free)
    image = cv2.imread(str(out))
    assert image.shape == (500, 600, 3)   # 240 x 200 scaled up to 600 on its long side
    scale = 600 / 240
    on_path = [tuple(np.round(p * scale).astype(int)) for p in (result.path[:-1] + result.path[1:]) / 2]
    assert all(np.abs(image[y, x].astype(int) - RED).sum() < 60 for x, y in on_path)
    assert (np.abs(image.astype(int) - RED).sum(axis=2) < 60).sum() > 300   # a line, not a dot


def test_png_for_a_plan_and_a_scenario_and_a_bad_target(block_map, tmp_path):
    done = run_app("--map", tmp_path / "block.png", "--generations", 2, "--population", 8, "--png", tmp_path / "a.png",
                   "--out", tmp_path / "a.rrd", "--quiet")
    assert done.returncode == 0 and cv2.imread(str(tmp_path / "a.png")) is not None
    refused = run_app("--map", tmp_path / "block.png", "--png", tmp_path / "a.jpg")
    assert refused.returncode == 2 and "--png" in refused.stderr and "must end in .png" in refused.stderr


def test_the_nav_path_faces_along_the_path_and_files_are_rounded(tmp_path):
    out = tmp_path / "lab.yaml"
    done = run_app("--map", "maps/lab.yaml", "--start-m", "-4.5,3.0", "--goal-m", "4.5,-3.0", "--radius-m", "0.15",
                   "--population", 30, "--generations", 15, "--path-out", out, "--out", tmp_path / "lab.rrd")
    assert done.returncode == 0, done.stderr
    assert "= (-4.500, 3.000) -> (4.500, -3.000) m, robot radius 3 px = 0.15 m" in done.stdout
    message = yaml.safe_load(out.read_text())
    assert message["header"]["stamp"] == {"sec": 0, "nanosec": 0} and "&" not in out.read_text()
    xy = np.array([[p["pose"]["position"]["x"], p["pose"]["position"]["y"]] for p in message["poses"]])
    for k, pose in enumerate(message["poses"]):
        q = pose["pose"]["orientation"]
        yaw = 2 * math.atan2(q["z"], q["w"])
        step = xy[min(k + 1, len(xy) - 1)] - xy[max(k, 1) - 1 if k == len(xy) - 1 else k]
        assert abs(math.remainder(yaw - math.atan2(step[1], step[0]), 2 * math.pi)) < 1e-5
        assert q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0, abs=1e-5)
    json_out = tmp_path / "lab.json"
    run_app("--map", "maps/lab.yaml", "--start-m", "-4.5,3.0", "--goal-m", "4.5,-3.0", "--population", 30,
            "--generations", 15, "--path-out", json_out, "--out", tmp_path / "lab.rrd")
    record = json.loads(json_out.read_text())
    for value in [*np.ravel(record["path_px"]), *np.ravel(record["path_m"]), record["length_px"]]:
        assert value == round(value, DECIMALS) and len(repr(float(value)).split(".")[-1]) <= DECIMALS


def test_headings_of_a_polyline():
    assert headings(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])).tolist() == [0.0, math.pi / 2, math.pi / 2]
    assert headings(np.array([[3.0, 4.0]])).tolist() == [0.0]


def test_default_recordings_go_to_the_current_folder_by_planner(block_map, tmp_path):
    for planner in ("ea", "exact"):
        done = run_app("--map", "block.png", "--planner", planner, "--generations", 2, "--population", 8, "--quiet",
                       cwd=tmp_path)
        assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "recordings").iterdir()) == ["block-exact.rrd", "block.rrd"]
    bad = run_app("--map", "block.png", "--start", "100,100", cwd=tmp_path / "recordings")   # no block.png here
    assert bad.returncode == 2 and not (tmp_path / "recordings" / "recordings").exists()


def test_a_numpy_map_loads_like_its_image(tmp_path):
    image = block_image()
    np.save(tmp_path / "block.npy", image >= 128)
    np.save(tmp_path / "levels.npy", np.where(image >= 128, 255, 0).astype(np.uint8))
    cv2.imwrite(str(tmp_path / "block.png"), image)
    expected = load_map(tmp_path / "block.png").free
    for name in ("block.npy", "levels.npy"):
        assert np.array_equal(load_map(tmp_path / name).free, expected)
    np.save(tmp_path / "cube.npy", np.ones((2, 3, 4), dtype=bool))
    with pytest.raises(MapError, match="2-D"):
        load_map(tmp_path / "cube.npy")
    np.save(tmp_path / "grey.npy", np.full((5, 5), 128, np.uint8))
    with pytest.raises(MapError, match="bool"):
        load_map(tmp_path / "grey.npy")
    done = run_app("--map", tmp_path / "block.npy", "--generations", 2, "--population", 8, "--out", tmp_path / "n.rrd")
    assert done.returncode == 0 and "map        block (240x200)" in done.stdout


def test_the_example_maps_load_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_map(example("maze")).free.shape == (1000, 1000)
    assert example("lab").suffix == ".yaml" and example("maze").parent == PROJECT / "maps"
    with pytest.raises(MapError, match="no such example map"):
        example("atlantis")


@pytest.mark.parametrize("planner", ["exact", "mnhs"])
def test_the_exact_and_grid_planners_keep_metre_endpoints(tmp_path, planner):
    out = tmp_path / "path.csv"
    done = run_app("--map", "maps/lab.yaml", "--start-m", "-4.49,2.99", "--goal-m", "4.43,-2.91",
                   "--radius-m", "0.15", "--planner", planner, "--path-out", out, "--out", tmp_path / "run.rrd")
    assert done.returncode == 0, done.stderr
    assert "joined to the endpoints off them" in done.stdout
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    assert rows[0, 2:].tolist() == [-4.49, 2.99] and rows[-1, 2:].tolist() == [4.43, -2.91]
    # The cells' centres are the second and the last but one points: the joins lie inside those cells.
    assert np.array_equal(rows[1, :2], np.floor(rows[0, :2]) + 0.5)
    assert np.array_equal(rows[-2, :2], np.floor(rows[-1, :2]) + 0.5)


@pytest.mark.slow
def test_the_example_maps_are_installed_with_the_package(tmp_path):
    import shutil
    import subprocess
    import sys
    import zipfile

    source = tmp_path / "source"   # a copy, so that the build leaves nothing in the project
    shutil.copytree(PROJECT, source, ignore=shutil.ignore_patterns(".git", ".venv*", "build", "recordings", "studies",
                                                                   "__pycache__", "*.egg-info", "benchmarks", "tests"))
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", tmp_path / "wheel", source],
                           capture_output=True, text=True, timeout=600)
    assert built.returncode == 0, built.stderr
    site = tmp_path / "site"
    zipfile.ZipFile(next((tmp_path / "wheel").glob("*.whl"))).extractall(site)
    probe = ("import mnhs_taichi\n"
             "from mnhs_taichi.sim.scenario import load_scenario\n"
             "print(mnhs_taichi.__file__); print(mnhs_taichi.example('maze'));"
             "print(mnhs_taichi.load_map(mnhs_taichi.example('lab')).free.shape); print(load_scenario('door.toml').map)")
    shown = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                           env={**os.environ, "PYTHONPATH": str(site)})   # the wheel's files before the clone's
    assert shown.returncode == 0, shown.stderr
    package, maze, shape, door_map = shown.stdout.split("\n")[:4]
    assert package == str(site / "mnhs_taichi" / "__init__.py")
    assert maze == str(site / "mnhs_taichi" / "examples" / "maze.png")
    assert shape == "(200, 240)" and door_map == "far_gap.png"
