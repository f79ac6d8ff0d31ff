"""Hostile files, huge numbers and closed pipes (issue 24): each row answered with exit 2 and one short
line naming the field before any work, or a clean run; nothing left behind."""

import os
import stat
import subprocess
import sys
import time

import cv2
import pytest
from cli import APP, block_image, run_app
from conftest import PROJECT

SCENARIO = """
map = "{map}"
start = [10, 50]
goal = [189, 50]

[robot]
radius = 3.0
speed = {robot_speed}

[sim]
dt = {dt}
time_limit = 20.0

[[obstacles]]
shape = "disc"
radius = 8.0
path = {path}
speed = {speed}
"""


@pytest.fixture
def corridor(tmp_path):
    image = block_image()[:100, :200] * 0 + 255
    cv2.imwrite(str(tmp_path / "corridor.png"), image)
    return tmp_path


def scenario(folder, **fields) -> str:
    values = {"map": "corridor.png", "robot_speed": 50.0, "dt": 0.05, "path": "[[100, 12], [100, 88]]",
              "speed": 40.0, **fields}
    path = folder / "case.toml"
    path.write_text(SCENARIO.format(**values))
    return str(path)


def one_line(done) -> str:
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stderr.endswith("\n") and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert len(done.stderr) < 300
    return done.stderr


def left_in(folder) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_a_yaml_billion_laughs_is_refused_at_once(tmp_path):
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, 9):
        lines.append(f"{chr(97 + k)}: &{chr(97 + k)} [" + ", ".join([f"*{chr(96 + k)}"] * 9) + "]")
    lines.append("image: *i\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196")
    (tmp_path / "laughs.yaml").write_text("\n".join(lines))
    t0 = time.perf_counter()
    message = one_line(run_app("--map", tmp_path / "laughs.yaml", "--out", tmp_path / "x.rrd", timeout=60))
    assert time.perf_counter() - t0 < 30 and "aliases" in message
    assert left_in(tmp_path) == {"laughs.yaml"}


@pytest.mark.parametrize("fields, field", [
    ({"speed": 1e12}, "obstacles[0].speed"),
    ({"robot_speed": 1e300}, "robot.speed"),
    ({"speed": 1e6}, "obstacles[0].speed"),
    ({"dt": 1e-9}, "sim.dt"),
    ({"path": "[[12, 50]]", "speed": 0.0}, "obstacles[0]: overlaps the robot at the start"),
    ({"path": "[[188, 50]]", "speed": 0.0}, "obstacles[0]: a static obstacle over the goal"),
])
def test_huge_numbers_and_obstacles_on_the_endpoints_are_bad_input_up_front(corridor, fields, field):
    path = scenario(corridor, **fields)
    t0 = time.perf_counter()
    message = one_line(run_app("--scenario", path, "--out", corridor / "run.rrd", timeout=60))
    assert field in message and time.perf_counter() - t0 < 30
    assert left_in(corridor) == {"corridor.png", "case.toml"}


def test_a_non_finite_phase_says_so(corridor):
    path = scenario(corridor)
    text = open(path).read().replace("speed = 40.0", "speed = 40.0\nphase = inf")
    open(path, "w").write(text)
    assert "obstacles[0].phase: must be a finite number" in one_line(run_app("--scenario", path))


def test_a_path_file_in_a_folder_that_cannot_be_written_is_bad_input_before_planning(block_map, tmp_path):
    message = one_line(run_app("--map", tmp_path / "block.png", "--path-out", "/sys/path.json",
                               "--out", tmp_path / "run.rrd"))
    assert "--path-out /sys/path.json: cannot write in /sys" in message
    assert left_in(tmp_path) == {"block.png"}   # no recording left behind


def test_a_huge_png_is_refused_before_it_is_decoded(tmp_path):
    small = cv2.imencode(".png", block_image())[1].tobytes()
    # The same file with its header saying 16000 x 16000: refused from the header alone.
    huge = small[:16] + (16000).to_bytes(4, "big") + (16000).to_bytes(4, "big") + small[24:]
    (tmp_path / "huge.png").write_bytes(huge)
    message = one_line(run_app("--map", tmp_path / "huge.png", "--out", tmp_path / "x.rrd"))
    assert "16000 x 16000 px is more than the 50,000,000 cells" in message


def test_a_start_in_unknown_space_says_unknown(tmp_path):
    image = block_image()
    image[10:30, 10:30] = 205   # ROS's unknown grey
    cv2.imwrite(str(tmp_path / "unknown.png"), image)
    message = one_line(run_app("--map", tmp_path / "unknown.png", "--start", "15,15"))
    assert "start (15,15) is in unknown space (--unknown free lets the planner cross it)" in message


def test_speed_in_metres_is_reported_in_metres():
    message = one_line(run_app("--map", PROJECT / "maps" / "lab.yaml", "--speed-m", "0"))
    assert message.startswith("app.py: error: --speed-m must be a number of m/s")


def test_a_closed_pipe_ends_the_command_quietly(block_map, tmp_path):
    run = subprocess.Popen([sys.executable, str(APP), "--map", str(tmp_path / "block.png"), "--generations", "2",
                            "--population", "8", "--out", str(tmp_path / "run.rrd")],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    run.stdout.close()   # the reader is gone before the summary is printed, as with `| true`
    stderr = run.communicate(timeout=240)[1].decode()
    assert run.returncode == 141 and stderr == ""


def test_output_files_follow_the_umask(block_map, tmp_path):
    done = subprocess.run([sys.executable, str(APP), "--map", str(tmp_path / "block.png"), "--generations", "2",
                           "--population", "8", "--out", str(tmp_path / "run.rrd"), "--path-out",
                           str(tmp_path / "path.json"), "--quiet"], capture_output=True, text=True, timeout=240,
                          preexec_fn=lambda: os.umask(0o022), env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert done.returncode == 0, done.stderr
    for name in ("run.rrd", "path.json"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name
