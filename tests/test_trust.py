"""Trust under races, interrupts, unreachable goals and odd machines: each case of issue 11, reproduced."""

import ast
import os
import signal
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli import block_image, run_app, start_app, start_on_a_terminal, wait_until
from conftest import PROJECT
from rrd import read_recording

from mnhs_taichi import PlannerConfig, PlanStatus, plan
from mnhs_taichi.runtime import is_software


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trust")
    cv2.imwrite(str(folder / "block.png"), block_image())
    # A serpentine of 1 px corridors: the coarse seed grid closes them all, so the seed search runs
    # on the full 1200 x 1200 grid, for seconds.
    snake = np.full((1200, 1200), 255, np.uint8)
    snake[1::2, :] = 0
    snake[1::4, -1] = 255
    snake[3::4, 0] = 255
    cv2.imwrite(str(folder / "snake.png"), snake)
    walled = np.full((1200, 1200), 255, np.uint8)
    walled[:, 600:603] = 0
    cv2.imwrite(str(folder / "walled.png"), walled)
    return folder


def test_two_runs_on_one_out_leave_one_complete_recording(maps, tmp_path):
    out = tmp_path / "same.rrd"
    runs = [start_app("--map", maps / "block.png", "--generations", g, "--population", 20, "--out", out, "--quiet")
            for g in (6, 9)]
    codes = [run.wait(timeout=240) for run in runs]
    assert codes == [0, 0], [run.stderr.read() for run in runs]
    generations = read_recording(out)["/map/population"]["timelines"]["generation"]
    assert generations in (list(range(6)), list(range(9)))   # one run's, whole: the last writer's
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same.rrd"]


def blocked_on_a_pipe(tmp_path):
    """``app.py --scenario PIPE`` with the app inside its read of the scenario, a named pipe that
    stays empty until the test writes it: ``(process, writer fd)``, a state, not a moment. A
    writer's non-blocking open of a pipe succeeds only once a reader has it open; the kernel says
    when the reader sleeps in the read."""
    import errno

    pipe = tmp_path / "door.toml"
    os.mkfifo(pipe)
    run = start_app("--scenario", pipe, "--out", tmp_path / "door.rrd")

    def writer():
        try:
            return os.open(pipe, os.O_WRONLY | os.O_NONBLOCK)
        except OSError as error:
            assert error.errno == errno.ENXIO and run.poll() is None, run.stderr.read()
            return None

    fd = wait_until(writer, "the app to open its scenario")
    # Then until its main thread sleeps inside the read (Linux's wchan): a Ctrl-C that came while
    # the open was still returning would be noted but not acted on before the read blocked.
    wait_until(lambda: "pipe" in Path(f"/proc/{run.pid}/wchan").read_text(), "the app to wait in its read")
    return run, fd


def said(run, line: str, timeout: float = 60.0) -> str:
    """Reads stderr up to ``line`` (the app's answer to a Ctrl-C); a failure, not a hang, when it
    does not come."""
    import select

    if not select.select([run.stderr], [], [], timeout)[0]:
        run.kill()
        pytest.fail(f"no answer on stderr within {timeout:g} s, expected {line!r}")
    got = run.stderr.readline()
    assert got == line, got
    return got


def test_one_ctrl_c_before_the_run_stops_it_once_the_stage_is_over(tmp_path):
    run, writer = blocked_on_a_pipe(tmp_path)
    run.send_signal(signal.SIGINT)
    said(run, "app.py: stopping; Ctrl-C again to quit at once, without a recording\n")
    os.write(writer, (PROJECT / "maps" / "scenarios" / "door.toml").read_bytes().replace(b'"far_gap.png"',
                                                                                          f'"{PROJECT / "maps" / "far_gap.png"}"'.encode()))
    os.close(writer)   # the read ends: the scenario is checked, then the next stage sees the Ctrl-C
    stdout, stderr = run.communicate(timeout=120)
    assert run.returncode == 130 and stderr == "app.py: interrupted\n" and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["door.toml"]   # no recording, no temporary file


def test_a_second_ctrl_c_ends_at_once_without_a_traceback(tmp_path):
    run, writer = blocked_on_a_pipe(tmp_path)
    run.send_signal(signal.SIGINT)
    said(run, "app.py: stopping; Ctrl-C again to quit at once, without a recording\n")
    run.send_signal(signal.SIGINT)   # the app is still inside its read: only a second Ctrl-C ends it
    stdout, stderr = run.communicate(timeout=120)
    os.close(writer)
    assert run.returncode == 130 and stderr == "app.py: interrupted\n" and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["door.toml"]


@pytest.mark.slow
def test_ctrl_c_during_the_generations_stops_there(maps, tmp_path):
    out = tmp_path / "snake.rrd"
    # --stall 0: all 20 generations (the snake has no holes: else the first with a path is the last)
    run, wait_for = start_on_a_terminal("--map", maps / "snake.png", "--stall", "0", "--out", out)
    wait_for("planning:")   # the generations' bar: the seed search is over, the EA runs
    run.send_signal(signal.SIGINT)
    stdout, _ = run.communicate(timeout=120)
    assert run.returncode == 130
    assert "result     interrupted" in stdout
    generations = int(stdout.split("search     ")[1].split(" generation")[0])
    assert 1 <= generations < 20   # stopped inside the run (the leg-wise EA runs 20)
    rec = read_recording(out)
    assert rec["/map"]["static"] and "/map/population" in rec


@pytest.mark.slow
def test_ctrl_c_stops_the_grid_planner_too(maps, tmp_path):
    out = tmp_path / "grid.rrd"
    run, wait_for = start_on_a_terminal("--map", maps / "snake.png", "--planner", "mnhs", "--alpha", 3, "--out", out)
    wait_for("grid MNHS search")   # the search's spinner: the grid planner runs
    run.send_signal(signal.SIGINT)
    stdout, _ = run.communicate(timeout=120)
    shown = wait_for(None)
    assert run.returncode == 130, shown
    assert "result     interrupted" in stdout and "app.py: stopping;" in shown and "Traceback" not in shown
    assert read_recording(out)["/map"]["static"]


def test_a_walled_off_goal_is_answered_from_connectivity(maps, tmp_path):
    out = tmp_path / "walled.rrd"
    done = run_app("--map", maps / "walled.png", "--out", out)
    assert done.returncode == 1, done.stderr
    assert "start and goal are not connected" in done.stdout and "0 generations" in done.stdout
    assert read_recording(out)["/map"]["static"]


def test_a_large_disconnected_map_is_answered_before_any_search():
    free = np.ones((4000, 4000), dtype=bool)
    free[:, 2000] = False
    result = plan(free, config=PlannerConfig(generations=100))
    assert result.status is PlanStatus.NO_PATH and result.history == []
    assert result.notes == ["start and goal are not connected"] and result.timings["seed"] == 0


def test_open_on_a_headless_machine_says_so_in_one_line(maps, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = run_app("--map", maps / "block.png", "--generations", 2, "--population", 8, "--out", tmp_path / "o.rrd",
                   "--open", "--quiet", env=env)
    assert done.returncode == 0
    assert done.stderr.strip().splitlines() == [f"app.py: --open: no display here; open it elsewhere with: "
                                                f"python -m rerun {tmp_path / 'o.rrd'}"]


def test_software_rasterisers_are_told_from_gpus():
    for name in ("llvmpipe (LLVM 15.0.6, 256 bits)", "lavapipe", "SwiftShader Device (Subzero)"):
        assert is_software(name)
    for name in ("NVIDIA H100 80GB HBM3", "AMD Radeon RX 7900 XTX", "Intel(R) Arc(tm) A770 Graphics"):
        assert not is_software(name)


def test_arch_gpu_never_reports_a_software_rasteriser_as_a_gpu():
    done = subprocess.run(
        [sys.executable, "-c", "import warnings, mnhs_taichi\n"
         "with warnings.catch_warnings(record=True) as seen:\n"
         "    warnings.simplefilter('always')\n"
         "    gpu = mnhs_taichi.init('gpu')\n"
         "try:\n"
         "    vulkan = mnhs_taichi.init('vulkan')\n"
         "except mnhs_taichi.BackendError as error:\n"
         "    vulkan = 'none: ' + str(error)\n"
         "print(repr((gpu, vulkan, [str(w.message) for w in seen])))\n"],
        cwd=PROJECT, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    gpu, vulkan, messages = ast.literal_eval(done.stdout.strip().splitlines()[-1])
    if vulkan.startswith("vulkan (software: "):   # Mesa's lavapipe, say: usable, but not a GPU
        assert gpu in ("x64", "arm64") and any("software rasteriser" in m for m in messages)
    elif vulkan.startswith("none: "):             # no Vulkan driver at all
        assert "no VULKAN device" in vulkan
        assert gpu in ("x64", "arm64", "cuda") and (gpu == "cuda" or any("running on the CPU" in m for m in messages))
    else:                                         # a real GPU behind Vulkan
        assert vulkan == "vulkan" and gpu in ("cuda", "vulkan")


def test_progress_shows_every_long_stage_on_a_terminal_and_nothing_elsewhere(capsys):
    from mnhs_taichi.output.progress import Progress

    shown = Progress(total=3, enabled=True)
    for stage in ("seed", "search", "refine"):
        shown.on_stage(stage, True)
        shown.on_stage(stage, False)
    shown.close()
    err = capsys.readouterr().err
    for words in ("seed path", "grid MNHS search", "refining"):
        assert words in err
    hidden = Progress(total=3, enabled=None)   # stderr is not a terminal under pytest
    hidden.on_stage("seed", True)
    hidden.on_stage("seed", False)
    assert capsys.readouterr().err == ""


def test_small_output_defects(maps, tmp_path):
    from mnhs_taichi.engine.seeding import waypoints

    one_graph = PlannerConfig(legs=False)
    beta, leg_wise, note = waypoints(one_graph, 1440)
    assert beta == 64 and not leg_wise and "more than beta_max = 64" in note and "to fit" not in note
    beta, leg_wise, note = waypoints(one_graph, 29)
    assert beta == 37 and not leg_wise and note == "beta grown from 5 to 37 to fit the seed path's 29 waypoints"
    done = run_app("--map", maps / "block.png", "--generations", 1, "--population", 8, "--out", tmp_path / "one.rrd")
    assert done.returncode == 0 and "1 generation x 8 individuals" in done.stdout


def test_figure1_refuses_zero_neurons_in_one_line():
    done = subprocess.run([sys.executable, "-m", "mnhs_taichi.demos.figure1", "--alpha", "0"], cwd=PROJECT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
