"""Line-of-sight kernel benchmark: the paper workload, scaling, and the compile-vs-cache start.

    python benchmarks/los.py [--arch cpu|cuda|vulkan|gpu] [--repeat 30]

Prints markdown tables. The numpy reference point is a plain dense sampling check (every 0.5 px
along each segment, all segments of a generation at once), measured side by side in the same run.
The paper workload: P = 125 individuals, N = 7 points (beta = 5 plus source and goal), on the
1000 x 1000 complex-obstacles map, with random points (a first generation) and with a population
clustered near the path (a converged one, whose segments graze obstacles and so walk farther).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def numpy_sampling(free: np.ndarray, points: np.ndarray, step: float = 0.5) -> np.ndarray:
    """(P, N, N) lengths, inf where a sample every ``step`` px lands on an obstacle (or off the map)."""
    count, n = points.shape[:2]
    i, j = np.triu_indices(n, 1)
    a = points[:, i].reshape(-1, 2).astype(np.float64)
    b = points[:, j].reshape(-1, 2).astype(np.float64)
    lengths = np.hypot(*(b - a).T)
    samples = np.maximum(np.ceil(lengths / step).astype(int), 1) + 1
    owner = np.repeat(np.arange(len(a)), samples)
    offsets = np.arange(samples.sum()) - np.repeat(np.cumsum(samples) - samples, samples)
    t = offsets / (samples[owner] - 1)
    xy = a[owner] + t[:, None] * (b - a)[owner]
    height, width = free.shape
    cx, cy = np.floor(xy[:, 0]).astype(int), np.floor(xy[:, 1]).astype(int)
    inside = (cx >= 0) & (cx < width) & (cy >= 0) & (cy < height)
    ok = np.zeros(len(xy), dtype=bool)
    ok[inside] = free[cy[inside], cx[inside]]
    blocked = np.bincount(owner, weights=~ok, minlength=len(a)) > 0
    adj = np.zeros((count, n, n), dtype=np.float32)
    values = np.where(blocked, np.inf, lengths).reshape(count, -1)
    adj[:, i, j] = values
    adj[:, j, i] = values
    return adj


def timed(fn, repeat: int) -> float:
    fn()
    best = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best.append(time.perf_counter() - t0)
    return float(np.median(best))


def converged_population(free, count, n, rng):
    """Points near the optimal path of complex_1 (via the planner's own seed), like a late generation."""
    from mnhs_taichi.engine.seeding import seed_path
    from mnhs_taichi.sight import TaichiSight

    source, target = np.array([0.5, 0.5]), np.array([999.5, 999.5])
    route = seed_path(TaichiSight(free), source, target).points
    along = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    picks = np.sort(rng.uniform(0, along[-1], (count, n - 2)), axis=1)
    inner = np.stack([np.interp(picks, along, route[:, 0]), np.interp(picks, along, route[:, 1])], -1)
    inner = np.clip(inner + rng.normal(scale=3.0, size=inner.shape), 1, 999)
    ends = np.broadcast_to(source, (count, 1, 2)), np.broadcast_to(target, (count, 1, 2))
    return np.concatenate([ends[0], inner, ends[1]], axis=1).astype(np.float32)


def start_times() -> list[tuple[str, float]]:
    """Wall time of a fresh process's first kernel call, without and with Taichi's offline cache."""
    code = ("import time, numpy as np; t0 = time.perf_counter(); import mnhs_taichi; mnhs_taichi.init('cpu'); "
            "from kernels.los import pair_visibility; t1 = time.perf_counter(); "
            "pair_visibility(np.ones((100, 100), bool), np.full((2, 3, 2), 5.0, np.float32)); "
            "print(time.perf_counter() - t1, t1 - t0)")
    cache = Path(tempfile.mkdtemp(prefix="ticache-"))
    env = {**os.environ, "TI_OFFLINE_CACHE_FILE_PATH": str(cache)}
    rows = []
    for label in ("first call, empty offline cache (compile)", "first call, warm offline cache"):
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
        first, start = (float(v) for v in out.stdout.split())
        rows.append((label, first, start))
    shutil.rmtree(cache, ignore_errors=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()

    import importlib.util

    spec = importlib.util.spec_from_file_location("maps_generate", ROOT / "maps" / "generate.py")
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)

    import mnhs_taichi
    from mnhs_taichi.maps.grid import clearance

    running = mnhs_taichi.init(args.arch)
    from kernels.los import pair_visibility
    rng = np.random.default_rng(0)
    free = generate.all_maps()["complex_1"] >= 128
    field = clearance(free)
    print(f"# line-of-sight benchmark (Taichi backend: {running}; median of {args.repeat} runs)\n")
    print("## paper workload: P = 125, N = 7, 1000 x 1000 complex_1\n")
    print("| population | implementation | ms / generation | segments / s | speed-up |")
    print("|---|---|---:|---:|---:|")
    for label, points in (("random (generation 0)", rng.uniform(1, 999, (125, 7, 2)).astype(np.float32)),
                          ("converged (near the path)", converged_population(free, 125, 7, rng))):
        segments = 125 * 21
        t_numpy = timed(lambda: numpy_sampling(free, points), max(3, args.repeat // 10))
        t_plain = timed(lambda: pair_visibility(free, points), args.repeat)
        t_field = timed(lambda: pair_visibility(free, points, clearance=field), args.repeat)
        for name, t in (("numpy dense sampling (0.5 px)", t_numpy), ("Taichi exact walk", t_plain),
                        ("Taichi exact walk + clearance skip", t_field)):
            print(f"| {label} | {name} | {t * 1e3:.3f} | {segments / t:,.0f} | {t_numpy / t:.0f}x |")

    print("\n## scaling with N (P = 125, 1000 x 1000 complex_1, random points, clearance skip)\n")
    print("| N | segments | ms / call | segments / s |")
    print("|---:|---:|---:|---:|")
    for n in (7, 12, 22, 52):
        points = rng.uniform(1, 999, (125, n, 2)).astype(np.float32)
        t = timed(lambda: pair_visibility(free, points, clearance=field), args.repeat)
        segments = 125 * n * (n - 1) // 2
        print(f"| {n} | {segments:,} | {t * 1e3:.3f} | {segments / t:,.0f} |")

    print("\n## scaling with map size (P = 125, N = 7, complex_1 scaled, random points)\n")
    print("| map | ms / call, plain | ms / call, clearance skip | numpy sampling ms |")
    print("|---|---:|---:|---:|")
    import cv2

    for size in (500, 1000, 2000, 4000):
        big = cv2.resize(free.astype(np.uint8), (size, size), interpolation=cv2.INTER_NEAREST).astype(bool)
        big_field = clearance(big)
        points = rng.uniform(1, size - 1, (125, 7, 2)).astype(np.float32)
        t_plain = timed(lambda: pair_visibility(big, points), args.repeat)
        t_field = timed(lambda: pair_visibility(big, points, clearance=big_field), args.repeat)
        t_numpy = timed(lambda: numpy_sampling(big, points), 3)
        print(f"| {size} x {size} | {t_plain * 1e3:.3f} | {t_field * 1e3:.3f} | {t_numpy * 1e3:.1f} |")

    print("\n## start-up (fresh process, CPU)\n")
    print("| case | first kernel call s | import + init s |")
    print("|---|---:|---:|")
    for label, first, start in start_times():
        print(f"| {label} | {first:.3f} | {start:.3f} |")


if __name__ == "__main__":
    main()
