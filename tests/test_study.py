"""The alpha/beta study (``python -m mnhs_taichi.study``): a 3-trial study, a resumed one, two
workers on one storage, the grid mode and bad arguments. The study needs the ``study`` extra
(Optuna, matplotlib), which the README's test install includes.

The problem is a 200 x 240 map with one block, so every trial is quick and the exact optimum has an
independent reference: the rectangle oracle.
"""

import csv
import json
import os
import subprocess
import sys

import pytest
from cli import block_image, wait_until
from conftest import PROJECT

pytest.importorskip("optuna", reason="the study extra: pip install -e '.[study]'")

from mnhs_taichi.oracles.rectangles import any_angle_optimum
from mnhs_taichi.study import report
from mnhs_taichi.study.space import GRID, PARAMS, paper_params


def study(tmp_path, *args, timeout=600) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(PROJECT)}
    return subprocess.run([sys.executable, "-m", "mnhs_taichi.study", *map(str, args)], check=False,
                          cwd=tmp_path,
                          capture_output=True, text=True, timeout=timeout, env=env)


def table(path) -> list[dict]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def trial_numbers(out) -> list[int]:
    return sorted(int(row["trial"]) for row in table(out / "trials.csv"))


def test_a_three_trial_study_measures_against_the_exact_optimum(tmp_path, block_map):
    done = study(tmp_path, "--maps", block_map, "--seeds", 2, "--trials", 3, "--name", "three")
    assert done.returncode == 0, done.stderr
    out = tmp_path / "studies" / "three"
    for name in ("trials.csv", "runs.csv", "pareto.csv", "pareto.png", "heatmap_quality.png",
                 "heatmap_time.png", "heatmap_fallback.png", "summary.md", "study.log"):
        assert (out / name).stat().st_size > 0, name
    trials = table(out / "trials.csv")
    assert trial_numbers(out) == [0, 1, 2]
    paper = paper_params()
    first = next(row for row in trials if row["trial"] == "0")
    assert first["paper"] == "True" and all(float(first[p]) == paper[p] for p in PARAMS)
    runs = table(out / "runs.csv")
    assert len(runs) == 3 * 2 and {row["seed"] for row in runs} == {"0", "1"}
    free = block_image() >= 128
    optimum = any_angle_optimum(free, (0.5, 0.5), (239.5, 199.5))
    for row in runs:
        assert float(row["optimum"]) == pytest.approx(optimum, rel=1e-9)
        assert row["found"] == "True"
        assert float(row["ratio"]) >= 1.0 - 1e-12            # no path beats the exact optimum
        assert float(row["ratio"]) == pytest.approx(float(row["length"]) / float(row["optimum"]), rel=1e-12)
    # The front is what a brute-force dominance check over trials.csv says it is.
    points = {int(r["trial"]): (float(r["custom_ratio"]), float(r["custom_time_s"])) for r in trials}
    front = {k for k, (q, t) in points.items()
             if not any(q2 <= q and t2 <= t and (q2, t2) != (q, t) for q2, t2 in points.values())}
    assert {int(r["trial"]) for r in table(out / "pareto.csv")} == front
    assert "| custom |" in (out / "summary.md").read_text()


def test_a_study_resumes_where_it_stopped(tmp_path, block_map):
    args = ("--maps", block_map, "--seeds", 1, "--name", "again")
    assert study(tmp_path, *args, "--trials", 2).returncode == 0
    out = tmp_path / "studies" / "again"
    before = {row["trial"]: row for row in table(out / "trials.csv")}
    done = study(tmp_path, *args, "--trials", 4)
    assert done.returncode == 0, done.stderr
    after = {row["trial"]: row for row in table(out / "trials.csv")}
    assert sorted(map(int, after)) == [0, 1, 2, 3]
    for number, row in before.items():          # the first two trials were kept, not run again
        assert after[number] == row
    assert "4 of 4 trials complete" in done.stdout
    # The same command once more runs nothing, and a study made with other settings is refused.
    assert study(tmp_path, *args, "--trials", 4).returncode == 0
    assert trial_numbers(out) == [0, 1, 2, 3]
    refused = study(tmp_path, "--maps", block_map, "--seeds", 2, "--name", "again", "--trials", 4)
    assert refused.returncode == 2 and "made with other" in refused.stderr


def test_two_workers_on_one_storage_lose_and_repeat_no_trial(tmp_path, block_map):
    import optuna

    shared = tmp_path / "shared.log"        # a journal file named by --storage, as every worker sees it
    done = study(tmp_path, "--maps", block_map, "--seeds", 1, "--trials", 6, "--jobs", 2, "--storage", shared,
                 "--name", "pair")
    assert done.returncode == 0, done.stderr
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(shared)))
    trials = optuna.load_study(study_name="pair", storage=storage).get_trials()
    assert sorted(t.number for t in trials) == list(range(6))
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert all(len(t.user_attrs["runs"]) == 1 for t in trials)
    assert trial_numbers(tmp_path / "studies" / "pair") == list(range(6))


def test_the_grid_mode_runs_alpha_beta_cells_once_each(tmp_path, block_map):
    done = study(tmp_path, "--maps", block_map, "--seeds", 1, "--grid", "--trials", 3, "--jobs", 2)
    assert done.returncode == 0, done.stderr
    trials = table(tmp_path / "studies" / "grid" / "trials.csv")
    cells = [(int(row["alpha"]), int(row["beta"])) for row in trials]
    assert len(cells) == 3 and len(set(cells)) == 3
    assert all(a in GRID["alpha"] and b in GRID["beta"] for a, b in cells)
    assert (paper_params()["alpha"], paper_params()["beta"]) in cells
    paper = paper_params()
    for row in trials:                           # the other four knobs stay at the paper's values
        assert all(float(row[p]) == paper[p] for p in ("population", "generations", "crossover", "mutation"))


@pytest.mark.parametrize("args, says", [
    (["--seeds", "0"], "--seeds must be >= 1"),
    (["--trials", "-1"], "--trials must be >= 1"),
    (["--jobs", "0"], "--jobs must be >= 1"),
    (["--maps", "nowhere"], "'nowhere' is no family"),
    (["--grid", "--trials", "99"], "the grid has 20 cells"),
    (["--storage", "bogus://x/y"], "--storage bogus://x/y"),
    (["--name", "a/b"], "--name must be a plain name"),
    (["--seeds", "many"], "invalid int value"),
    (["--colour"], "unrecognized arguments"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, says):
    done = study(tmp_path, *args, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("study: error:") and says in lines[0], done.stderr
    assert not (tmp_path / "studies").exists() or not any((tmp_path / "studies").rglob("*.csv"))


def test_the_pareto_front_and_recommendation_rules():
    points = [(1.0, 5.0), (1.001, 1.0), (1.002, 2.0), (1.0, 6.0), (1.0005, 3.0)]
    assert sorted(report.pareto(points)) == [0, 1, 4]
    trials = [{"trial": i, "families": {"f": {"ratio": q, "time_s": t}}} for i, (q, t) in enumerate(points)]
    # within 1e-4 of the best quality (1.0): trials 0 and 3; the faster is 0
    assert report.recommend(trials, "f")["trial"] == 0


def test_beating_the_paper_counts_lengths_equal_to_1e_6():
    def trial(ratio, seconds):
        return {"families": {"f": {"ratio": ratio, "time_s": seconds}}}

    paper = trial(1.000010, 5.0)
    assert report.beats(trial(1.0000105, 1.0), paper, "f")        # as short to 1e-6, and faster
    assert not report.beats(trial(1.000012, 1.0), paper, "f")      # 2e-6 longer: not as good
    assert report.beats(trial(1.000001, 5.0), paper, "f")          # shorter, as fast
    assert not report.beats(trial(1.0000101, 5.0), paper, "f")     # the same on both
    assert not report.beats(trial(1.0, 6.0), paper, "f")           # shorter but slower



def test_an_out_folder_that_cannot_be_made_is_bad_input(tmp_path, block_map):
    done = study(tmp_path, "--maps", block_map, "--seeds", 1, "--trials", 1, "--out", "/sys/study")
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert done.stderr.startswith("study: error: --out /sys/study: cannot be written")


def test_another_study_s_results_are_never_overwritten(tmp_path, block_map):
    first = study(tmp_path, "--maps", block_map, "--seeds", 1, "--trials", 1, "--name", "mine", "--quiet")
    assert first.returncode == 0, first.stderr
    summary = (tmp_path / "studies" / "mine" / "summary.md").read_text()
    (tmp_path / "studies" / "mine" / "study.log").unlink()   # as in a fresh clone: results, no storage
    again = study(tmp_path, "--maps", block_map, "--seeds", 1, "--trials", 1, "--name", "mine", "--quiet")
    assert again.returncode == 2 and "holds the results of another study" in again.stderr
    grid = study(tmp_path, "--maps", block_map, "--seeds", 1, "--grid", "--trials", 1, "--out", "studies/mine")
    assert grid.returncode == 2 and "holds the results of another study" in grid.stderr
    assert (tmp_path / "studies" / "mine" / "summary.md").read_text() == summary


def test_two_commands_on_one_storage_sample_differently(tmp_path, block_map):
    shared = tmp_path / "shared.log"
    args = ("--maps", block_map, "--seeds", 1, "--trials", 10, "--storage", shared, "--quiet")
    runs = [subprocess.Popen([sys.executable, "-m", "mnhs_taichi.study", *map(str, args), "--out", f"out{k}"],
                             cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env={**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(PROJECT)})
            for k in range(2)]
    assert [run.wait(timeout=600) for run in runs] == [0, 0], [run.stderr.read() for run in runs]
    import optuna

    trials = optuna.load_study(study_name="default", storage=optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(shared)))).get_trials()
    sampled = [tuple(sorted(t.params.items())) for t in trials if "fixed_params" not in t.system_attrs]
    assert len(sampled) >= 6 and len(set(sampled)) == len(sampled)   # none repeats another's parameters


def test_the_same_seed_with_one_worker_gives_the_same_trials(tmp_path, block_map):
    params = []
    for name in ("one", "two"):
        done = study(tmp_path, "--maps", block_map, "--seeds", 1, "--trials", 4, "--seed", 7, "--name", name, "--quiet")
        assert done.returncode == 0, done.stderr
        params.append([{k: row[k] for k in PARAMS} for row in table(tmp_path / "studies" / name / "trials.csv")])
    assert params[0] == params[1] and len(params[0]) == 4


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_trials_and_the_same_command_resumes(tmp_path, block_map):
    import signal

    import optuna

    # 30 trials of 3 runs: far more than run before the interrupt, however fast this machine is.
    args = [sys.executable, "-m", "mnhs_taichi.study", "--maps", str(block_map), "--seeds", "3",
            "--trials", "30", "--name", "cut"]
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(PROJECT)}
    log = tmp_path / "studies" / "cut" / "study.log"

    def trials():
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(log)))
        return optuna.load_study(study_name="cut", storage=storage).get_trials()

    process = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    wait_until(lambda: log.exists() and any(t.state == optuna.trial.TrialState.COMPLETE for t in trials()),
               "the first finished trial", timeout=300, every=0.5)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr
    kept = [t for t in trials() if t.state == optuna.trial.TrialState.COMPLETE]
    assert 1 <= len(kept) < 30
    assert not any(t.state == optuna.trial.TrialState.RUNNING for t in trials())
    assert len(table(tmp_path / "studies" / "cut" / "trials.csv")) == len(kept)   # results of what finished
    more = len(kept) + 1                          # the same study, one trial more
    done = study(tmp_path, *args[3:-4], "--trials", more, "--name", "cut")
    assert done.returncode == 0, done.stderr
    assert sorted(r["trial"] for r in table(tmp_path / "studies" / "cut" / "trials.csv")) == \
        sorted(str(t.number) for t in trials() if t.state == optuna.trial.TrialState.COMPLETE)
    assert len(table(tmp_path / "studies" / "cut" / "trials.csv")) == more


def test_a_study_on_an_sqlite_url(tmp_path, block_map):
    import sqlite3

    database = tmp_path / "lite.db"
    done = study(tmp_path, "--maps", block_map, "--seeds", 2, "--trials", 3, "--storage", f"sqlite:///{database}",
                 "--name", "lite", "--quiet")
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(database) as db:   # read with SQL, not through Optuna
        states = db.execute("SELECT t.state FROM trials t JOIN studies s ON s.study_id = t.study_id "
                            "WHERE s.study_name = 'lite'").fetchall()
        runs = db.execute("SELECT value_json FROM trial_user_attributes WHERE key = 'runs'").fetchall()
    assert [s for (s,) in states] == ["COMPLETE"] * 3
    assert [len(json.loads(v)) for (v,) in runs] == [2, 2, 2]   # one run per seed
    assert trial_numbers(tmp_path / "studies" / "lite") == [0, 1, 2]
