"""ROS map_server maps: the three modes and negate against map_server's formulas, unknown space,
metres <-> pixels, the default route, the path file, and every error naming its key."""

import csv
import json
import math

import cv2
import numpy as np
import pytest
import yaml
from cli import run_app
from conftest import PROJECT

from mnhs_taichi import MapError, PlannerConfig, load_map, plan
from mnhs_taichi.maps.frames import px_to_world, world_to_px
from mnhs_taichi.geometry import validate_path
from mnhs_taichi.maps.grid import resolve_endpoints

LEVELS = np.arange(256, dtype=np.uint8).reshape(16, 16)   # every gray level once


def map_server(v: int, mode: str, negate: bool, occupied: float, free: float, alpha: int = 255) -> int:
    """nav2_map_server's map_io rules for one pixel, written out from its documentation."""
    shade = v / 255.0
    p = shade if negate else 1.0 - shade
    if mode == "raw":
        value = round(shade * 255)
        return value if 0 <= value <= 100 else -1
    if mode == "scale" and alpha != 255:
        return -1
    if p > occupied:
        return 100
    if p < free:
        return 0
    return -1 if mode == "trinary" else int(np.rint((p - free) / (occupied - free) * 100))


def write_ros_map(folder, pixels, name="m", **meta):
    cv2.imwrite(str(folder / f"{name}.png"), pixels)
    body = {"image": f"{name}.png", "resolution": 0.05, "origin": [-2.0, -1.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, **meta}
    body = {k: v for k, v in body.items() if v is not None}
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(body))
    return folder / f"{name}.yaml"


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1])
def test_modes_and_negate_follow_map_server(tmp_path, mode, negate):
    path = write_ros_map(tmp_path, LEVELS, mode=mode, negate=negate, occupied_thresh=0.6, free_thresh=0.3)
    m = load_map(path, unknown="blocked")
    expected = np.vectorize(lambda v: map_server(int(v), mode, bool(negate), 0.6, 0.3))(LEVELS)
    np.testing.assert_array_equal(m.unknown if m.unknown is not None else np.zeros_like(m.free), expected == -1)
    # A costmap's lethal threshold is 100: 0..99 may be crossed, 100 is an obstacle, -1 is unknown.
    np.testing.assert_array_equal(m.free, (expected >= 0) & (expected < 100))
    crossing = load_map(path, unknown="free")
    np.testing.assert_array_equal(crossing.free, expected != 100)
    assert m.resolution == 0.05 and m.origin == (-2.0, -1.0)


def test_scale_mode_takes_transparency_for_unknown(tmp_path):
    rgba = np.zeros((2, 2, 4), np.uint8)
    rgba[..., :3] = 254
    rgba[..., 3] = [[255, 0], [128, 255]]
    m = load_map(write_ros_map(tmp_path, rgba, mode="scale"))
    np.testing.assert_array_equal(m.unknown, [[False, True], [True, False]])


def test_unknown_space_is_blocked_by_default_even_without_the_yaml():
    pgm = load_map(PROJECT / "maps" / "lab.pgm")
    ros = load_map(PROJECT / "maps" / "lab.yaml")
    np.testing.assert_array_equal(pgm.unknown, ros.unknown)   # 205 is unknown either way
    assert not pgm.free[pgm.unknown].any() and not ros.free[ros.unknown].any()
    result = plan(ros, config=PlannerConfig(population=30, generations=15))
    cells = np.floor(result.path).astype(int)
    assert result.feasible and not ros.unknown[cells[:, 1], cells[:, 0]].any()
    assert validate_path(ros.free, result.path)   # every segment stays out of unknown space
    plain = load_map(PROJECT / "maps" / "maze.png")
    assert plain.unknown is None   # black and white: nothing unknown


def test_metres_and_pixels_round_trip_on_both_axes_with_an_offset_origin():
    rng = np.random.default_rng(2)
    points = rng.uniform(0, 200, (50, 2))
    metres = px_to_world(points, 0.05, (-6.0, -5.0), 200)
    np.testing.assert_allclose(world_to_px(metres, 0.05, (-6.0, -5.0), 200), points, atol=1e-9)
    # The image's top-left corner is the map frame's (ox, oy + H r); y grows up, rows grow down.
    np.testing.assert_allclose(px_to_world([[0, 0], [240, 200]], 0.05, (-6.0, -5.0), 200), [[-6.0, 5.0], [6.0, -5.0]])
    # SPEC: cell (col, row) has its centre at ox + (col + 0.5) r, oy + (H - row - 0.5) r.
    col, row = 17, 42
    np.testing.assert_allclose(px_to_world([[col + 0.5, row + 0.5]], 0.05, (-6.0, -5.0), 200),
                               [[-6.0 + 17.5 * 0.05, -5.0 + (200 - 42 - 0.5) * 0.05]])
    lab = load_map(PROJECT / "maps" / "lab.yaml")
    np.testing.assert_allclose(lab.to_pixels(lab.to_world(points)), points, atol=1e-9)


def test_the_default_route_on_a_map_with_unknown_corners_is_connected_and_in_the_largest_region():
    lab = load_map(PROJECT / "maps" / "lab.yaml")
    start, goal = resolve_endpoints(lab.free)
    assert not lab.free[0, 0] and lab.free[start[1], start[0]] and lab.free[goal[1], goal[0]]
    from mnhs_taichi.maps.grid import connected, free_region

    assert connected(lab.free, start, goal) and free_region(lab.free)[start[1], start[0]]
    # Nearest the corners within that region: no cell of it is closer to the top-left corner.
    rows, cols = np.nonzero(free_region(lab.free))
    assert math.hypot(start[0] + 0.5, start[1] + 0.5) == np.hypot(cols + 0.5, rows + 0.5).min()
    # A map with free corners keeps the paper's rule, even when they are not connected.
    walled = np.ones((30, 30), bool)
    walled[:, 15] = False
    assert resolve_endpoints(walled) == ((0, 0), (29, 29))


@pytest.mark.parametrize("suffix", [".json", ".csv", ".yaml"])
def test_a_plan_from_metres_writes_the_path_file(tmp_path, suffix):
    out = tmp_path / f"path{suffix}"
    done = run_app("--map", "maps/lab.yaml", "--start-m", "-4.5,3.0", "--goal-m", "4.5,-3.0", "--radius-m", "0.15",
                   "--population", 30, "--generations", 15, "--path-out", out, "--out", tmp_path / "lab.rrd")
    assert done.returncode == 0, done.stderr
    lab = load_map(PROJECT / "maps" / "lab.yaml")
    assert " m (EA" in done.stdout or " m\n" in done.stdout
    if suffix == ".json":
        record = json.loads(out.read_text())
        path = np.asarray(record["path_px"])
        assert record["status"] == "found" and record["seed"] == 0
        # The metre endpoints exactly, not their cells' centres (-4.5 m is the corner of cell 30).
        assert path[0].tolist() == [30.0, 40.0] and path[-1].tolist() == [210.0, 160.0]
        np.testing.assert_allclose(record["path_m"], lab.to_world(path))
        assert record["path_m"][0] == [-4.5, 3.0] and record["path_m"][-1] == [4.5, -3.0]
        assert record["length_m"] == pytest.approx(record["length_px"] * 0.05)
        assert record["length_px"] == pytest.approx(float(np.sum(np.hypot(*np.diff(path, axis=0).T))))
        # --radius-m 0.15 at 0.05 m/px: 3 px from every obstacle square (dense samples, brute force).
        ys, xs = np.nonzero(~lab.free)
        steps = [np.linspace(a, b, int(np.ceil(np.hypot(*(b - a)) / 0.25)) + 1) for a, b in zip(path[:-1], path[1:])]
        samples = np.concatenate(steps)
        dx = np.maximum(np.abs(samples[:, None, 0] - (xs + 0.5)) - 0.5, 0.0)
        dy = np.maximum(np.abs(samples[:, None, 1] - (ys + 0.5)) - 0.5, 0.0)
        assert np.hypot(dx, dy).min() >= 3.0 - 1e-6
    elif suffix == ".csv":
        rows = list(csv.DictReader(out.read_text().splitlines()))
        assert list(rows[0]) == ["x_px", "y_px", "x_m", "y_m"]
        px = np.array([[float(r["x_px"]), float(r["y_px"])] for r in rows])
        metres = np.array([[float(r["x_m"]), float(r["y_m"])] for r in rows])
        # By the frame's own formula: x = ox + x_px r, y = oy + (H - y_px) r (origin -6, -5; r 0.05; H 200).
        np.testing.assert_allclose(metres, np.stack([-6.0 + px[:, 0] * 0.05, -5.0 + (200 - px[:, 1]) * 0.05], 1),
                                   atol=1e-6)
        assert metres[-1].tolist() == [4.5, -3.0]
    else:
        message = yaml.safe_load(out.read_text())
        assert message["header"]["frame_id"] == "map"
        xy = [[p["pose"]["position"]["x"], p["pose"]["position"]["y"]] for p in message["poses"]]
        assert xy[0] == [-4.5, 3.0] and xy[-1] == [4.5, -3.0] and len(xy) >= 2


def test_the_path_file_without_a_scale_leaves_the_metres_out(tmp_path):
    out = tmp_path / "p.csv"
    done = run_app("--map", "no_obstacle.png", "--generations", 2, "--population", 8, "--path-out", out,
                   "--out", tmp_path / "n.rrd")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert rows and all(r["x_m"] == "" and r["y_m"] == "" for r in rows)


@pytest.mark.parametrize("change, message", [
    ({"resolution": None}, "missing key resolution"),
    ({"image": "nowhere.png"}, "image nowhere.png: no such file"),
    ({"free_thresh": 1.5}, "free_thresh must be a number in [0, 1]"),
    ({"occupied_thresh": -0.1}, "occupied_thresh must be a number in [0, 1]"),
    ({"free_thresh": 0.7}, "free_thresh 0.7 must be below occupied_thresh 0.65"),
    ({"mode": "fuzzy"}, "mode must be one of trinary, scale, raw"),
    ({"origin": [1, 2]}, "origin must be [x, y, yaw]"),
    ({"origin": [0, 0, 0.5]}, "origin yaw 0.5: only maps with yaw 0"),
    ({"resolution": 0}, "resolution must be a positive number"),
    ({"negate": 2}, "negate must be 0 or 1"),
])
def test_bad_yaml_is_one_line_naming_the_key(tmp_path, change, message):
    path = write_ros_map(tmp_path, LEVELS, **change)
    with pytest.raises(MapError) as caught:
        load_map(path)
    assert message in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize("args, message", [
    (["--map", "maps/maze.png", "--start-m", "1,2"], "--start-m needs a map with a scale"),
    (["--map", "maps/lab.yaml", "--start-m", "100,2"], "--start-m 100,2 is off the map (x in [-6, 6), y in [-5, 5) m)"),
    (["--map", "maps/lab.yaml", "--start", "30,40", "--start-m", "-4.5,3"], "--start and --start-m name the same point"),
    (["--map", "maps/lab.yaml", "--radius-m", "-1"], "--radius-m must be a finite number of m >= 0"),
    (["--map", "maps/lab.yaml", "--radius", "3", "--radius-m", "0.15"], "--radius and --radius-m give the same"),
    (["--map", "maps/maze.png", "--path-out", "/tmp/p.yaml"], "a nav_msgs/Path YAML is in metres"),
    (["--map", "maps/lab.yaml", "--path-out", "/tmp/p.txt"], "the suffix must be one of .json, .csv"),
    (["--map", "maps/lab.yaml", "--unknown", "maybe"], "invalid choice: 'maybe'"),
])
def test_bad_metre_and_path_options_exit_2_in_one_line(args, message):
    done = run_app(*args)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert message in done.stderr
