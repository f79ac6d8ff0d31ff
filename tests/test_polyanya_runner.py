"""``benchmarks/movingai.py --polyanya``: how the rows go to a user's Polyanya scenario runner and
how its answers come back, against a stand-in runner that answers the straight-line distance
between the points it was given (nothing of Polyanya is needed)."""

import importlib.util
import json
import math
import stat
import sys

import pytest
from conftest import MOVINGAI, PROJECT

RUNNER = '''#!{python}
import math, sys
mesh, scen = sys.argv[1], sys.argv[2]
lines = open(scen).read().split("\\n")
assert lines[0] == "version 1" and open(mesh).read() == "mesh"
print("index;micro;successor_calls;generated;pushed;popped;pruned_post_pop;length;gridcost")
rows = [line.split("\\t") for line in lines[1:] if line]
for k, f in enumerate(rows[:int({keep})]):
    sx, sy, gx, gy = map(float, f[4:8])
    assert all(v % 1 == 0.5 for v in (sx, sy, gx, gy))   # cell centres
    print(f"{{k}};{{100 * (k + 1)}};0;0;0;0;0;{{math.hypot(gx - sx, gy - sy)!r}};{{f[8]}}")
'''


def movingai():
    spec = importlib.util.spec_from_file_location("movingai_benchmark", PROJECT / "benchmarks" / "movingai.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def runner(tmp_path, keep: str = "1e9"):
    path = tmp_path / "scenariorunner"
    path.write_text(RUNNER.format(python=sys.executable, keep=keep))
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def test_the_rows_go_as_cell_centres_and_come_back_in_seconds(tmp_path):
    rows = [row for row in json.loads((MOVINGAI / "exact_optima.json").read_text()) if row["map"] == "den312d.map"][:3]
    (tmp_path / "den312d.mesh").write_text("mesh")
    found = movingai().polyanya(runner(tmp_path), tmp_path, rows)
    assert sorted(found) == sorted(("den312d.map", row["scen_index"]) for row in rows)
    for k, row in enumerate(rows):
        seconds, length = found["den312d.map", row["scen_index"]]
        (sx, sy), (gx, gy) = row["start"], row["goal"]
        assert seconds == pytest.approx(100e-6 * (k + 1))
        assert length == math.hypot(gx - sx, gy - sy)   # both ends at their cells' centres (the runner checks)
        assert length <= row["exact"] + 1e-6             # the straight line bounds the optimum below


def test_a_missing_mesh_or_a_short_answer_is_one_clear_error(tmp_path):
    rows = [row for row in json.loads((MOVINGAI / "exact_optima.json").read_text()) if row["map"] == "den312d.map"][:3]
    with pytest.raises(SystemExit, match="no Polyanya mesh"):
        movingai().polyanya(runner(tmp_path), tmp_path, rows)
    (tmp_path / "den312d.mesh").write_text("mesh")
    with pytest.raises(SystemExit, match="2 answers for 3 rows"):
        movingai().polyanya(runner(tmp_path, keep="2"), tmp_path, rows)
    with pytest.raises(SystemExit, match="cannot run"):
        movingai().polyanya(tmp_path / "nothing", tmp_path, rows)
