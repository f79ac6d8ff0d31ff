"""Every kernel on the Vulkan backend against x64 on the same inputs (``benchmarks/parity.py``), in
subprocesses (a process runs one Taichi backend). On Mesa's lavapipe this is the Vulkan backend run
on the CPU, not a GPU: it proves the kernels compile and agree there, not how fast a GPU runs them.

Integer and boolean results bit for bit; float32 segment lengths to 1e-3 px (SPEC's eps), infinite in
the same places; a whole plan with one seed the same path and history to the bit."""

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import PROJECT

pytestmark = pytest.mark.vulkan



def parity(arch: str, out) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(PROJECT / "benchmarks" / "parity.py"), "--arch", arch, str(out)],
                          capture_output=True, text=True, timeout=600, cwd=PROJECT,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


@pytest.fixture(scope="module")
def vulkan_device():
    probe = subprocess.run([sys.executable, "-c", "import mnhs_taichi; print(mnhs_taichi.init('vulkan'))"],
                           capture_output=True, text=True, timeout=300, cwd=PROJECT)
    if probe.returncode != 0 and "no VULKAN device or driver" in probe.stderr:
        pytest.skip("no Vulkan device here (Debian: apt-get install mesa-vulkan-drivers)")
    assert probe.returncode == 0, probe.stderr
    return probe.stdout.strip().splitlines()[-1]


def test_every_kernel_and_a_whole_plan_agree_on_vulkan_and_x64(tmp_path, vulkan_device):
    import importlib.util

    spec = importlib.util.spec_from_file_location("parity", PROJECT / "benchmarks" / "parity.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    runs = {}
    for arch in ("cpu", "vulkan"):
        done = parity(arch, tmp_path / f"{arch}.npz")
        assert done.returncode == 0, done.stderr
        runs[arch] = dict(np.load(tmp_path / f"{arch}.npz"))
    assert str(runs["cpu"]["backend"]) == "x64" and str(runs["vulkan"]["backend"]).startswith("vulkan")
    assert module.compare(runs["cpu"], runs["vulkan"]) == []
    # The comparison has something to compare: blocked and free pairs, a path from every search.
    pairs = runs["cpu"]["pairs"]
    assert np.isinf(pairs).sum() > 1000 and np.isfinite(pairs).sum() > 1000
    assert len(runs["cpu"]["exact_path"]) >= 2 and len(runs["cpu"]["astar8_path"]) > 100 and len(runs["cpu"]["plan_path"]) >= 2
    assert len(runs["cpu"]["chain"]) > 3


def test_the_compiled_grid_search_says_it_runs_on_the_host_on_vulkan(vulkan_device):
    code = ("import warnings, numpy as np, mnhs_taichi\n"
            "mnhs_taichi.init('vulkan')\n"
            "from mnhs_taichi.search.mnhs import mnhs_grid\n"
            "with warnings.catch_warnings(record=True) as caught:\n"
            "    warnings.simplefilter('always')\n"
            "    found = mnhs_grid(np.ones((30, 40), bool), (0, 0), (39, 29), alpha=1, core='compiled')\n"
            "print(found.cost, len(caught), caught[0].message if caught else '')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=PROJECT)
    assert done.returncode == 0, done.stderr
    cost, count, message = done.stdout.strip().split(" ", 2)
    assert float(cost) == pytest.approx(29 * 2 ** 0.5 + 10) and count == "1" and "Python loop" in message


def test_the_int64_probe_answers_before_the_exact_planner_runs(vulkan_device):
    code = ("import mnhs_taichi\nfrom mnhs_taichi.runtime import supports_int64\n"
            "mnhs_taichi.init('vulkan')\nprint(supports_int64())\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=PROJECT)
    # lavapipe has shaderInt64; a device without it answers False, and --planner exact says so in one line.
    assert done.returncode == 0 and done.stdout.strip().splitlines()[-1] == "True", done.stderr
