"""One short check for a machine with a real GPU: the Taichi backend against x64, side by side.

    python benchmarks/gpu_check.py --arch cuda      # or vulkan; a few minutes

Each backend runs in a process of its own (a process runs one Taichi backend): kernel throughput
(segments a second of the line-of-sight kernel, one launch of the paper's generation and of a big
batch), the planner's time per stage on the paper's maps and two Moving AI rows (seed 0), and the
parity run of ``parity.py`` (every kernel and a whole plan, against x64). Prints one markdown table
and exits 1 on any mismatch. On Mesa's lavapipe, ``--arch vulkan`` runs the Vulkan backend on the
CPU: the table then checks the code path, not a GPU's speed.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT / "tests" / "data" / "movingai"
PAPER = ("one_obstacle", "complex_1", "maze")
ROWS = (("8room_000.map", 0), ("maze512-4-0.map", 0))


def measure(arch: str) -> dict:
    import mnhs_taichi

    running = mnhs_taichi.init(arch)
    from kernels import los
    from mnhs_taichi import PlannerConfig, load_map, plan
    from mnhs_taichi.maps.grid import clearance

    free = load_map(ROOT / "maps" / "complex_1.png").free
    field = clearance(free)
    rng = np.random.default_rng(0)
    out = {"backend": running, "throughput": {}, "plans": {}}
    for label, shape in (("paper generation (125 x 7 points)", (125, 7, 2)), ("big batch (2000 x 12 points)", (2000, 12, 2))):
        points = rng.uniform(1, 999, size=shape).astype(np.float32)
        los.pair_visibility(free, points, clearance=field)   # compile / warm up
        runs = 5
        t0 = time.perf_counter()
        for _ in range(runs):
            los.pair_visibility(free, points, clearance=field)
        seconds = (time.perf_counter() - t0) / runs
        out["throughput"][label] = shape[0] * shape[1] * (shape[1] - 1) / 2 / seconds
    rows = json.loads((MOVINGAI / "exact_optima.json").read_text())
    problems = [(name, load_map(ROOT / "maps" / f"{name}.png"), None, None) for name in PAPER]
    for name, k in ROWS:
        row = [r for r in rows if r["map"] == name][k]
        problems.append((f"{name} {row['scen_index']}", load_map(MOVINGAI / name), tuple(row["start"]), tuple(row["goal"])))
    for label, grid_map, start, goal in problems:
        result = plan(grid_map, start, goal, PlannerConfig(), seed=0)
        out["plans"][label] = {"length": result.length, "timings": result.timings}
    return out


def worker(arch: str) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / "out.json"
        done = subprocess.run([sys.executable, __file__, "--worker", arch, str(target)], capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"gpu_check: the {arch} run failed: {done.stderr.strip().splitlines()[-1:]}")
        return json.loads(target.read_text())


def parity(arch: str) -> list[str]:
    import importlib.util

    spec = importlib.util.spec_from_file_location("parity", ROOT / "benchmarks" / "parity.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    with tempfile.TemporaryDirectory() as folder:
        files = {}
        for name in ("cpu", arch):
            files[name] = Path(folder) / f"{name}.npz"
            done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "parity.py"), "--arch", name,
                                   str(files[name])], capture_output=True, text=True)
            if done.returncode != 0:
                return [f"the {name} parity run failed: {done.stderr.strip().splitlines()[-1:]}"]
        return module.compare(dict(np.load(files["cpu"])), dict(np.load(files[arch])))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cuda", choices=("cuda", "vulkan", "gpu"))
    parser.add_argument("--worker", nargs=2, metavar=("ARCH", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        Path(args.worker[1]).write_text(json.dumps(measure(args.worker[0])))
        return 0
    base, other = worker("cpu"), worker(args.arch)
    print(f"# {other['backend']} against {base['backend']}, side by side\n")
    print("| what | x64 | " + args.arch + " | ratio |\n|---|---:|---:|---:|")
    for label, rate in base["throughput"].items():
        mine = other["throughput"][label]
        print(f"| line of sight, {label}, segments/s | {rate:,.0f} | {mine:,.0f} | {mine / rate:.2f} |")
    mismatches = []
    for label, run in base["plans"].items():
        mine = other["plans"][label]
        stages = ", ".join(f"{k} {v:.2f}" for k, v in mine["timings"].items() if k != "total" and v > 0)
        print(f"| plan {label}, s (x64 length {run['length']:.3f}; {args.arch}: {stages}) | "
              f"{run['timings']['total']:.2f} | {mine['timings']['total']:.2f} | "
              f"{mine['timings']['total'] / run['timings']['total']:.2f} |")
        if mine["length"] != run["length"]:
            mismatches.append(f"plan {label}: length {mine['length']!r} against {run['length']!r}")
    mismatches += parity(args.arch)
    print(f"| parity (every kernel, a whole plan, seed 0) | | | {'equal' if not mismatches else 'MISMATCH'} |")
    for line in mismatches:
        print(f"- {line}")
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
