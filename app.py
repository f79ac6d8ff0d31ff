"""mnhs-taichi: plan a robot path on a map image and record every generation for the Rerun viewer.

    python app.py --map maps/maze.png            # the paper's defaults; writes recordings/maze.rrd
    python app.py --map maze.png --open          # a bare name is looked up in maps/ too

Exit status: 0 path found, 1 no path found (the recording is still written), 2 bad input (one line
on stderr naming the problem), 130 interrupted by Ctrl-C (the generations so far are recorded).
"""

import argparse
import math
import signal
import subprocess
import sys
from pathlib import Path

from mnhs_taichi import EndpointError, MapError, load_map
from mnhs_taichi.grid import check_cell, inflate
from mnhs_taichi.runtime import ARCHES, BackendError

PROJECT = Path(__file__).resolve().parent
EXIT_FOUND, EXIT_NO_PATH, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class BadInput(Exception):
    """Raised for anything the user must fix; the message is one line."""


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise BadInput(message)


def cell_arg(text: str) -> tuple[int, int]:
    parts = text.replace(" ", "").split(",")
    try:
        x, y = (int(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y with two integers, got {text!r}") from None
    return x, y


def build_parser() -> Parser:
    p = Parser(prog="app.py", description="EA + Multi-Neuron Heuristic Search path planner (Kala et al.) "
               "with Taichi line of sight and a Rerun recording.")
    p.add_argument("--map", required=True, help="map image (PNG/JPG/BMP/PGM/TIFF) or Moving AI .map; "
                   "a bare name is also looked up in maps/")
    p.add_argument("--alpha", type=int, default=2, help="MNHS neurons (paper: 2)")
    p.add_argument("--beta", type=int, default=5, help="waypoints per individual (paper: 5)")
    p.add_argument("--population", type=int, default=125, help="individuals (paper: 125)")
    p.add_argument("--generations", type=int, default=100, help="generations (paper: 100)")
    p.add_argument("--elite", type=int, default=2, help="elite count (paper: 2)")
    p.add_argument("--crossover", type=float, default=0.78, help="crossover fraction (paper: 0.78)")
    p.add_argument("--mutation", type=float, default=0.06, help="mutation rate (paper: 0.06)")
    p.add_argument("--seed", type=int, default=0, help="random seed; the same seed gives the same path")
    p.add_argument("--radius", type=float, default=0.0, help="robot radius in px (default 0: a point)")
    p.add_argument("--start", type=cell_arg, help="start cell X,Y (column,row); default: free cell "
                   "nearest the top-left corner")
    p.add_argument("--goal", type=cell_arg, help="goal cell X,Y; default: free cell nearest the "
                   "bottom-right corner")
    p.add_argument("--monotone", action="store_true", help="only edges that go forward (paper IV-A)")
    p.add_argument("--planner", choices=("ea", "mnhs"), default="ea", help="ea: the fused planner; "
                   "mnhs: grid MNHS alone, its search recorded step by step")
    p.add_argument("--stop", choices=("optimal", "first"), default="optimal", help="MNHS stopping rule")
    p.add_argument("--seed-fraction", type=float, default=0.2, help="share of the first population "
                   "seeded from a coarse-grid path (0: the paper's random start)")
    p.add_argument("--no-refine", action="store_true", help="report the EA's best path as it is")
    p.add_argument("--arch", choices=ARCHES, default="cpu", help="Taichi backend (gpu falls back to cpu)")
    p.add_argument("--out", type=Path, help="recording file (default recordings/<map name>.rrd)")
    p.add_argument("--open", action="store_true", help="open the recording in the Rerun viewer")
    p.add_argument("--speed", type=float, default=200.0, help="robot speed in px/s for the replay")
    p.add_argument("--invert", action="store_true", help="dark pixels are free, light are obstacles")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    return p


def find_map(name: str) -> Path:
    path = Path(name)
    if not path.exists() and not path.is_absolute() and len(path.parts) == 1 and (PROJECT / "maps" / name).exists():
        return PROJECT / "maps" / name
    return path


def prepare(args):
    """Everything that can be wrong with the input, checked before Taichi starts."""
    from mnhs_taichi.planner import PlannerConfig

    config = PlannerConfig(alpha=args.alpha, beta=args.beta, population=args.population,
                           generations=args.generations, elite=args.elite, crossover=args.crossover,
                           mutation=args.mutation, radius=args.radius, monotone=args.monotone,
                           stop=args.stop, planner=args.planner, seed_fraction=args.seed_fraction,
                           refine=not args.no_refine)
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise BadInput(f"--speed must be a positive number of px/s, got {args.speed}")
    grid_map = load_map(find_map(args.map), invert=args.invert)
    free = inflate(grid_map.free, config.radius)
    for role, cell in (("start", args.start), ("goal", args.goal)):
        if cell is not None:
            check_cell(free, cell, role, grid_map.free)
    if not free.any():
        raise BadInput(f"--radius {config.radius}: no free cell is left on {grid_map.name} after inflation")
    out = args.out or PROJECT / "recordings" / f"{grid_map.name}.rrd"
    if out.suffix != ".rrd":
        raise BadInput(f"--out {out}: a recording file must end in .rrd")
    if out.exists() and not out.is_file():
        raise BadInput(f"--out {out}: exists and is not a file")
    if not out.parent.is_dir():
        raise BadInput(f"--out {out}: folder {out.parent} does not exist")
    return grid_map, config, out


class Progress:
    """A progress bar on stderr while the planner runs (off when quiet or not a terminal)."""

    def __init__(self, total: int, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="gen", desc="planning", dynamic_ncols=True, leave=False)

    def on_generation(self, snap) -> None:
        if self.bar is not None:
            best = snap.record.best
            self.bar.set_postfix_str(f"best {best:.1f} px, feasible {snap.record.feasible_share:.0%}"
                                     if math.isfinite(best) else "no feasible path yet")
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class Observers:
    """Fan one planner notification out to several observers."""

    def __init__(self, *observers):
        self.observers = [o for o in observers if o is not None]

    def __getattr__(self, name):
        handlers = [getattr(o, name) for o in self.observers if hasattr(o, name)]
        if not handlers:
            raise AttributeError(name)
        return lambda *args: [h(*args) for h in handlers]


def summary(grid_map, result, arch: str, out: Path) -> str:
    config = result.config
    timings = result.timings
    stages = ", ".join(f"{k} {v:.2f}" for k, v in timings.items() if k != "total" and v >= 0.005)
    state = {"found": "found", "no path": "NO PATH FOUND", "interrupted": "interrupted"}[result.status.value]
    if result.feasible:
        length = f"length {result.length:.2f} px"
        if math.isfinite(result.ea_length) and config.refine:
            length += f" (EA best {result.ea_length:.2f} px before refinement)"
    else:
        length = "no collision-free path"
    lines = [
        f"map        {grid_map.name} ({grid_map.width}x{grid_map.height})  planner {config.planner}  "
        f"arch {arch}  seed {result.seed}",
        f"route      start {result.start} -> goal {result.goal}" + (f", robot radius {config.radius:g} px"
                                                                    if config.radius else ""),
        f"result     {state}: {length}",
    ]
    if config.planner == "ea":
        beta = f"beta {result.beta}" + (f" (grown from {config.beta})" if result.beta != config.beta else "")
        lines.append(f"search     {len(result.history)} generations x {config.population} individuals, "
                     f"{beta}, alpha {config.alpha}")
    elif result.search is not None:
        lines.append(f"search     grid MNHS, alpha {config.alpha}: {result.search.expanded} cells expanded")
    lines.extend(f"note       {note}" for note in result.notes)
    lines.append(f"time       {timings['total']:.2f} s ({stages})")
    lines.append(f"recording  {out}")
    return "\n".join(lines)


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        grid_map, config, out = prepare(args)
        import mnhs_taichi

        arch = mnhs_taichi.init(args.arch) if config.planner == "ea" else "none (grid search)"
    except (BadInput, MapError, EndpointError, BackendError, ValueError) as error:
        print(f"app.py: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT

    from mnhs_taichi.planner import PlanStatus, plan
    from mnhs_taichi.recording import RerunRecorder

    recorder = RerunRecorder(out, speed=args.speed, search=config.planner == "mnhs",
                             run_id=f"{grid_map.name}/{args.seed}")
    progress = Progress(config.generations, enabled=not args.quiet and sys.stderr.isatty()
                        and config.planner == "ea")
    interrupted = []

    def on_interrupt(signum, frame):
        interrupted.append(signum)
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a second Ctrl-C stops at once

    previous = signal.signal(signal.SIGINT, on_interrupt)
    try:
        result = plan(grid_map, start=args.start, goal=args.goal, config=config, seed=args.seed,
                      recorder=Observers(recorder, progress), should_stop=lambda: bool(interrupted))
    except BaseException:
        progress.close()
        recorder.abort()
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
    progress.close()
    recorder.close()
    if not args.quiet:
        print(summary(grid_map, result, arch, out))
    if args.open:
        subprocess.Popen([sys.executable, "-m", "rerun", str(out)])
    if result.status is PlanStatus.INTERRUPTED:
        return EXIT_INTERRUPTED
    return EXIT_FOUND if result.feasible else EXIT_NO_PATH


if __name__ == "__main__":
    sys.exit(main())
