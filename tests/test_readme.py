"""The README's examples run as written."""

import re

import numpy as np
import pytest
from conftest import PROJECT

from mnhs_taichi import PlannerConfig, plan
from mnhs_taichi.geometry import validate_path

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def test_the_python_section_runs(monkeypatch):
    text = (PROJECT / "README.md").read_text()
    section = text[text.index("## Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(PROJECT)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    res, free, optimum = namespace["res"], namespace["free"], namespace["optimum"]
    # The re-aimed run: from the robot's float point, valid on the changed map, whose wall now leaves
    # the straight line free: the path is that line (the Euclidean distance, an independent bound).
    assert res.feasible and res.path[0].tolist() == [20.3, 61.7] and res.path[-1].tolist() == [154.5, 60.5]
    assert validate_path(free, res.path)
    assert res.length == pytest.approx(np.hypot(154.5 - 20.3, 60.5 - 61.7), rel=1e-12)
    assert optimum == pytest.approx(149.0, rel=1e-12)   # the exact planner's, cell centre to cell centre
    assert validate_path(free, namespace["slow_but_exact"].path)
    # The prepared map's answers are the lazy search's (the kept graphs dropped first).
    from mnhs_taichi.maps import memo

    memo.forget()
    lazy = [plan(free, s, g, PlannerConfig(planner="exact")).length for s, g in namespace["ends"]]
    assert namespace["optima"] == pytest.approx(lazy, rel=1e-12)
