"""The command line: exit codes, one-line errors, the recording read back, Ctrl-C, safe writes."""

import signal
import subprocess
import sys

import cv2
import numpy as np
import pytest
from cli import block_image, run_app, start_app, wait_until
from conftest import PROJECT
from rrd import blueprint_views, component, read_recording, scalars

PER_GENERATION = ["/map/population", "/map/best/waypoints", "/map/best/edges", "/map/best/path",
                  "/fitness/best", "/fitness/mean", "/stats/feasible_share"]
STATIC = ["/map", "/map/start", "/map/goal", "/config"]


@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    folder = tmp_path_factory.mktemp("maps")
    image = block_image()
    cv2.imwrite(str(folder / "block.png"), image)
    walled = image.copy()
    walled[:, 180:190] = 0
    cv2.imwrite(str(folder / "walled.png"), walled)
    return folder


def test_run_writes_every_entity_at_every_generation(small_map, tmp_path):
    out = tmp_path / "run.rrd"
    done = run_app("--map", small_map / "block.png", "--generations", 6, "--population", 24, "--out", out,
                   "--radius", 3, "--speed", 400)
    assert done.returncode == 0, done.stderr
    assert "result     found" in done.stdout and str(out) in done.stdout
    assert "Traceback" not in done.stderr
    rec = read_recording(out)
    for entity in STATIC:
        assert rec[entity]["static"], entity
    for entity in PER_GENERATION:
        assert sorted(set(rec[entity]["timelines"]["generation"])) == list(range(6)), entity
    # One row per generation; the refined final path is an entity of its own, from the last generation on.
    assert rec["/map/best/path"]["timelines"]["generation"] == [0, 1, 2, 3, 4, 5]
    assert rec["/map/final/path"]["timelines"] == {"generation": [5]}
    assert rec["/map/population"]["timelines"]["generation"] == list(range(6))
    assert set(rec["/map/robot"]["timelines"]) == {"sim_time"}
    robot = rec["/map/robot"]["timelines"]["sim_time"]
    assert len(robot) > 10 and robot[0] == 0 and robot == sorted(robot)
    # The robot drives the final path at --speed 400 px/s: it arrives at length / 400 s, and every
    # position it is drawn at lies on that path.
    final = np.asarray(component(out, "/map/final/path", "LineStrips2D:strips")[0][0], dtype=np.float64)
    length = float(np.hypot(*np.diff(final, axis=0).T).sum())
    assert abs(robot[-1] * 1e-9 - length / 400.0) < 1e-6
    positions = np.concatenate([np.asarray(p, dtype=np.float64) for p in component(out, "/map/robot", "Points2D:positions")])
    a, b = final[:-1], final[1:]
    for q in positions:
        t = np.clip(np.einsum("ij,ij->i", q - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
        assert np.min(np.hypot(*(a + t[:, None] * (b - a) - q).T)) < 1e-3
    assert np.allclose(positions[[0, -1]], final[[0, -1]], atol=1e-3)
    assert rec["__blueprints__"] >= 1
    best = scalars(out, "/fitness/best")
    assert len(best) == 6 and all(b2 <= b1 + 1e-6 for b1, b2 in zip(best, best[1:]))  # elitism
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]


def test_no_path_exits_1_and_still_records(small_map, tmp_path):
    out = tmp_path / "none.rrd"
    done = run_app("--map", small_map / "walled.png", "--generations", 3, "--population", 10, "--out", out)
    assert done.returncode == 1, done.stderr
    assert "NO PATH FOUND" in done.stdout and "start and goal are not connected" in done.stdout
    rec = read_recording(out)
    # Answered from connectivity: the map and the problem are recorded, no generation ran.
    assert rec["/map"]["static"] and rec["/config"]["static"]
    assert "/stats/feasible_share" not in rec and "/map/robot" not in rec


def test_grid_planner_records_the_search_neuron_by_neuron(small_map, tmp_path):
    out = tmp_path / "grid.rrd"
    done = run_app("--map", small_map / "block.png", "--planner", "mnhs", "--alpha", 3, "--out", out)
    assert done.returncode == 0, done.stderr
    rec = read_recording(out)
    neurons = [e for e in rec if e.startswith("/map/search/neuron_")]
    assert "/map/search/neuron_1" in neurons and len(neurons) >= 2
    assert len(rec["/map/search/neuron_1"]["timelines"]["search_step"]) > 5
    assert "/map/robot" in rec and rec["/map/final/path"]["static"] and "/map/best/path" not in rec
    # The grid planner's view shows the map and the config, no empty fitness plots.
    assert blueprint_views(out) == {("2D", "map"), ("TextDocument", "config")}


def test_a_bare_map_name_is_found_in_maps(tmp_path):
    out = tmp_path / "bare.rrd"
    done = run_app("--map", "no_obstacle.png", "--generations", 2, "--population", 8, "--out", out, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert out.exists()


BAD = [
    (["--map", "missing.png"], "no such file"),
    (["--map", "{empty}"], "empty file"),
    (["--map", "{corrupt}"], "not a readable image"),
    (["--map", "{black}"], "no free cell"),
    (["--map", "{block}", "--start", "100,100"], "start (100,100) is inside an obstacle"),
    (["--map", "{block}", "--goal", "500,5"], "goal (500,5) is off the map"),
    (["--map", "{block}", "--start", "3;4"], "expected X,Y"),
    (["--map", "{block}", "--goal", "1,2,3"], "expected X,Y"),
    (["--map", "{block}", "--alpha", "0"], "alpha must be an integer >= 1"),
    (["--map", "{block}", "--beta", "0"], "beta must be an integer >= 1"),
    (["--map", "{block}", "--population", "1"], "population must be an integer >= 2"),
    (["--map", "{block}", "--generations", "0"], "generations must be an integer >= 1"),
    (["--map", "{block}", "--elite", "125"], "elite must be in [0, population)"),
    (["--map", "{block}", "--elite", "-1"], "elite must be an integer >= 0"),
    (["--map", "{block}", "--crossover", "1.2"], "crossover must be in [0, 1]"),
    (["--map", "{block}", "--mutation", "-0.5"], "mutation must be in [0, 1]"),
    (["--map", "{block}", "--radius", "-1"], "radius must be a finite number >= 0"),
    (["--map", "{block}", "--radius", "500"], "no free cell is left"),
    (["--map", "{block}", "--alpha", "two"], "invalid int value"),
    (["--map", "{block}", "--arch", "metal"], "invalid choice"),
    (["--map", "{block}", "--out", "run.txt"], "must end in .rrd"),
    (["--map", "{block}", "--out", "/no/such/folder/x.rrd"], "does not exist"),
    (["--map", "{block}", "--speed", "0"], "--speed must be a number of px/s in [0.01, 1e+06]"),
    ([], "one of --map or --scenario is required"),
    (["--map", "{block}", "--seed", "-1"], "--seed must be an integer >= 0, got -1"),
    (["--map", "{block}", "--speed", "1e-9"], "--speed must be a number of px/s in"),
    (["--map", "{block}", "--speed", "nan"], "--speed must be a number of px/s in"),
    (["--map", "{block}", "--start", "-1,5"], "start (-1,5) is off the map"),
    (["--map", "{block}", "--out", "/sys/run.rrd"], "/sys/run.rrd: cannot write in /sys"),
    (["--map", "{truncated}"], "not a readable image"),
    (["--map", "{block}", "--no-refine", "--population", "1", "--alpha", "0"], "alpha must be an integer >= 1"),
]


@pytest.fixture(scope="module")
def bad_files(small_map):
    (small_map / "empty.png").write_bytes(b"")
    (small_map / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    cv2.imwrite(str(small_map / "black.png"), np.zeros((10, 10), np.uint8))
    whole = (small_map / "block.png").read_bytes()
    (small_map / "truncated.png").write_bytes(whole[: len(whole) // 2])
    return {"empty": small_map / "empty.png", "corrupt": small_map / "corrupt.png",
            "black": small_map / "black.png", "block": small_map / "block.png",
            "truncated": small_map / "truncated.png"}


def test_bad_input_exits_2_with_one_line_before_taichi_starts(bad_files):
    """All cases in one process: main() must answer each with exit 2 and one stderr line, without
    importing Taichi (validation comes first, so mistakes are answered at once)."""
    cases = [[arg.format(**bad_files) for arg in args] for args, _ in BAD]
    script = (
        "import sys, io, contextlib, json\n"
        "import app\n"
        "out = []\n"
        f"for args in {cases!r}:\n"
        "    err = io.StringIO()\n"
        "    with contextlib.redirect_stderr(err):\n"
        "        code = app.main(args)\n"
        "    out.append([code, err.getvalue()])\n"
        "print(json.dumps({'results': out, 'taichi': 'taichi' in sys.modules}))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], cwd=PROJECT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    import json

    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["taichi"] is False
    for (args, expected), (code, err) in zip(BAD, report["results"]):
        assert code == 2, (args, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("app.py: error: "), (args, err)
        assert expected in lines[0], (args, lines[0])


@pytest.mark.parametrize("name", ["corrupt", "truncated"])
def test_bad_input_from_the_shell_has_no_traceback(bad_files, name):
    done = run_app("--map", bad_files[name])
    assert done.returncode == 2 and done.stdout == ""
    # One line: neither a traceback nor libpng's own "libpng error: ..." on the terminal.
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr and "libpng" not in done.stderr


def test_one_config_problem_line_lists_every_problem(bad_files):
    done = run_app("--map", bad_files["block"], "--alpha", "0", "--mutation", "3", "--elite", "-2")
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    for name in ("alpha", "mutation", "elite"):
        assert name in done.stderr


@pytest.mark.slow
def test_ctrl_c_stops_after_the_generation_and_keeps_a_valid_recording(tmp_path):
    out = tmp_path / "stopped.rrd"
    # --stall 0: every generation (the maze has no holes: else the first with a path ends the run)
    process = start_app("--map", "maze.png", "--generations", "5000", "--stall", "0", "--out", out)
    wait_until(lambda: any(p.stat().st_size > 200_000 for p in tmp_path.glob(".stopped.rrd.*.tmp")),
               "generations in the temporary recording")
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "interrupted" in stdout and "Traceback" not in stderr
    generations = read_recording(out)["/map/population"]["timelines"]["generation"]
    assert 1 <= len(generations) < 5000 and generations == list(range(len(generations)))


def test_a_failed_run_never_replaces_an_earlier_recording(tmp_path):
    from mnhs_taichi.output.recording import RerunRecorder

    out = tmp_path / "keep.rrd"
    out.write_bytes(b"an earlier good recording")
    recorder = RerunRecorder(out)
    assert recorder.tmp.exists() and recorder.tmp.parent == tmp_path
    recorder.abort()
    assert out.read_bytes() == b"an earlier good recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.rrd"]
