"""The recording read back: what the observer was told, and nothing the planner did not hand it."""

import json

import numpy as np
import pytest
from maps_fixture import paper_map
from rrd import blueprint_views, component, read_recording, recording_ids

from mnhs_taichi import PlannerConfig, plan
from mnhs_taichi.output.recording import RecordingError, RerunRecorder

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def record(tmp_path, name="run.rrd", **config):
    free = paper_map("complex_2")[::5, ::5].copy()
    out = tmp_path / name
    recorder = RerunRecorder(out, speed=150.0, context={"arch": "x64"})
    result = plan(free, start=(3, 4), goal=(190, 185), config=PlannerConfig(**config), seed=7, observer=recorder)
    recorder.close()
    return out, result


def test_the_recording_holds_the_problem_the_final_path_and_the_ea_blueprint(tmp_path):
    out, result = record(tmp_path, population=20, generations=6)
    text = component(out, "/config", "TextDocument:text")[0][0]
    config = json.loads(text.split("```json\n")[1].split("\n```")[0])
    assert config["seed"] == 7 and config["generations"] == 6 and config["population"] == 20
    assert config["start"] == [3, 4] and config["goal"] == [190, 185]
    assert config["speed"] == 150.0 and config["arch"] == "x64"
    assert component(out, "/map/start", "Points2D:positions") == [[[3.5, 4.5]]]
    assert component(out, "/map/goal", "Points2D:positions") == [[[190.5, 185.5]]]
    final = component(out, "/map/final/path", "LineStrips2D:strips")
    assert len(final) == 1
    np.testing.assert_allclose(np.asarray(final[0][0]), result.path, rtol=0, atol=1e-4)  # float32 in the file
    rec = read_recording(out)
    # The final path is logged at the last generation (a fifth of 6 when this route runs in legs).
    assert rec["/map/final/path"]["timelines"] == {"generation": [len(result.history) - 1]}
    assert blueprint_views(out) == {("2D", "map"), ("TimeSeries", "fitness"), ("TimeSeries", "stats"),
                                    ("TextDocument", "config")}


def test_every_run_has_its_own_recording_id(tmp_path):
    first, _ = record(tmp_path, "a.rrd", population=10, generations=2)
    second, _ = record(tmp_path, "b.rrd", population=10, generations=2)
    assert len(recording_ids(first)) == 1 and recording_ids(first) != recording_ids(second)


def test_the_grid_planner_hands_its_search_to_the_recorder(tmp_path):
    out, result = record(tmp_path, planner="mnhs", alpha=2)
    frames = read_recording(out)["/map/search/neuron_1"]["timelines"]["search_step"]
    assert len(frames) > 10 and frames == sorted(frames)
    cells = sum(len(rows) for rows in component(out, "/map/search/neuron_1", "Points2D:positions"))
    cells += sum(len(rows) for rows in component(out, "/map/search/neuron_2", "Points2D:positions"))
    assert cells == result.expanded
    np.testing.assert_allclose(np.asarray(component(out, "/map/final/path", "LineStrips2D:strips")[0][0]),
                               result.path)


def test_a_folder_that_cannot_be_written_is_one_clear_error():
    # sysfs refuses new files to everyone, root included (a chmod'ed folder does not stop root).
    with pytest.raises(RecordingError, match=r"^/sys/run.rrd: cannot write in /sys: Permission denied$"):
        RerunRecorder("/sys/run.rrd")


def test_the_config_records_what_ran_beside_what_was_asked_and_progress_counts_it(tmp_path):
    from mnhs_taichi.output.progress import Progress

    free = paper_map("maze")
    out = tmp_path / "maze.rrd"
    progress = Progress(total=100, enabled=False)
    from mnhs_taichi import Observers

    recorder = RerunRecorder(out)
    # stall 0: every generation (on this map without holes the first with a path would end the run)
    result = plan(free, config=PlannerConfig(stall=0), seed=0, observer=Observers(recorder, progress))
    recorder.close()
    config = json.loads(component(out, "/config", "TextDocument:text")[0][0].split("```json\n")[1].split("\n```")[0])
    # The maze's route is evolved leg by leg: 24 individuals a leg for a fifth of the 100 generations.
    assert config["population"] == 125 and config["generations"] == 100
    assert config["effective"] == {"beta": result.beta, "generations": len(result.history), "population": 24,
                                   "leg_wise": True}
    assert len(result.history) == 20 and progress.total == 20
    # By default the maze (no holes) ends at its first generation with a path: the config says so.
    out = tmp_path / "stopped.rrd"
    recorder = RerunRecorder(out)
    result = plan(free, config=PlannerConfig(), seed=0, observer=recorder)
    recorder.close()
    text = component(out, "/config", "TextDocument:text")[-1][0]   # the last, as the viewer shows it
    config = json.loads(text.split("```json\n")[1].split("\n```")[0])
    assert len(result.history) == 1 and config["effective"]["generations"] == 1
    assert config["generations"] == 100
