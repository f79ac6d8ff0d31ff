"""The README's examples run as written."""

import re

import pytest
from conftest import PROJECT

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def test_the_python_section_runs(monkeypatch):
    text = (PROJECT / "README.md").read_text()
    section = text[text.index("## Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(PROJECT)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    res = namespace["res"]
    assert res.feasible and res.path[0].tolist() == [20.3, 61.7]
    assert namespace["slow_but_exact"].feasible
