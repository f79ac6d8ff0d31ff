"""The study's scale-out on a real PostgreSQL: a throwaway cluster (Debian's PostgreSQL server,
``initdb`` as the ``postgres`` user in a temporary folder, a unix socket, no TCP), two study commands
started at once on a fresh database, as several machines start.

Needs the ``postgres`` extra (psycopg 3) and root (to run the server as ``postgres``), as CI has.
"""

import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from conftest import PROJECT

optuna = pytest.importorskip("optuna", reason="the study extra: pip install -e '.[study,postgres]'")
pytest.importorskip("psycopg", reason="the postgres extra: pip install -e '.[study,postgres]'")

pytestmark = [pytest.mark.slow, pytest.mark.postgres]


def bindir() -> Path | None:
    found = shutil.which("pg_config")
    if found is None:
        return None
    return Path(subprocess.run([found, "--bindir"], capture_output=True, text=True, check=True).stdout.strip())


@pytest.fixture(scope="module")
def database():
    server = bindir()
    if server is None or not (server / "initdb").exists():
        pytest.skip("no PostgreSQL server here (pg_config --bindir has no initdb)")
    if os.geteuid() != 0:
        pytest.skip("starting a throwaway PostgreSQL cluster needs root (to run it as the postgres user)")
    user = pwd.getpwnam("postgres")
    folder = Path(tempfile.mkdtemp(prefix="mnhs-pg-", dir="/tmp"))
    os.chmod(folder, 0o755)
    os.chown(folder, user.pw_uid, user.pw_gid)
    data = folder / "data"

    def as_postgres(*command):
        return subprocess.run(["runuser", "-u", "postgres", "--", *map(str, command)], capture_output=True,
                              text=True, timeout=120, check=True)

    as_postgres(server / "initdb", "-D", data, "-A", "trust", "-U", "postgres")
    as_postgres(server / "pg_ctl", "-D", data, "-l", folder / "log", "-w", "-o",
                f"-c listen_addresses='' -k {folder}", "start")
    try:
        as_postgres(server / "createdb", "-h", folder, "-U", "postgres", "studies")
        yield f"postgresql://postgres@/studies?host={folder}"
    finally:
        as_postgres(server / "pg_ctl", "-D", data, "-m", "immediate", "stop")
        shutil.rmtree(folder, ignore_errors=True)


def test_two_commands_started_at_once_on_a_fresh_database_lose_repeat_and_strand_no_trial(block_map, tmp_path, database):
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(PROJECT)}
    commands = [[sys.executable, "-m", "mnhs_taichi.study", "--maps", "block.png", "--seeds", "2", "--trials", "6",
                 "--storage", url, "--name", "pg", "--out", f"out{k}", "--quiet"]
                for k, url in enumerate((database, database.replace("postgresql://", "postgresql+psycopg2://")))]
    runs = [subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
            for command in commands]
    codes = [run.wait(timeout=900) for run in runs]
    assert codes == [0, 0], [run.stderr.read() for run in runs]
    url = database.replace("postgresql://", "postgresql+psycopg://")
    trials = optuna.load_study(study_name="pg", storage=url).get_trials()
    states = {t.state for t in trials}
    assert states == {optuna.trial.TrialState.COMPLETE}   # none lost to a failure, none left running
    numbers = [t.number for t in trials]
    assert sorted(numbers) == list(range(len(trials))) and 6 <= len(trials) <= 8
    assert all(len(t.user_attrs["runs"]) == 2 for t in trials)   # every complete trial carries its runs
    sampled = [tuple(sorted(t.params.items())) for t in trials if "fixed_params" not in t.system_attrs]
    assert len(set(sampled)) == len(sampled)
    for k in range(2):
        assert (tmp_path / f"out{k}" / "summary.md").exists()
