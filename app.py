"""mnhs-taichi: plan a robot path on a map image and record every generation for the Rerun viewer.

examples:
    python app.py --map maps/maze.png            # the paper's defaults; writes recordings/maze.rrd
    python app.py --map maze.png --open          # a bare name: a shipped map, from any folder
    python app.py --scenario maps/scenarios/crossing.toml --metrics crossing.json   # moving obstacles

exit status: 0 path found (with --scenario: the goal reached without a collision), 1 no path found
(the goal not reached in the time limit, or a collision; the recording is still written), 2 bad
input (one line on stderr naming the problem), 130 interrupted by Ctrl-C (what was done so far is
recorded; a second Ctrl-C stops at once without a recording), 141 stdout closed early (| head).
"""

import os
import signal
import sys
import warnings

EXIT_FOUND, EXIT_NO_PATH, EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_CLOSED_PIPE = 0, 1, 2, 130, 141
SPEED_RANGE = (1e-2, 1e6)   # px/s: the replay must fit Rerun's nanosecond timeline
VALUE_OPTIONS = ("--start", "--goal", "--start-m", "--goal-m")


def pair_arg(kind: type, what: str):
    """An argparse type for "X,Y": two ``kind`` values (finite ones for floats)."""
    import argparse
    import math

    def parse(text: str) -> tuple:
        try:
            x, y = (kind(p) for p in text.replace(" ", "").split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected X,Y with two {what}, got {text!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise argparse.ArgumentTypeError(f"expected X,Y with two finite {what}, got {text!r}")
        return x, y

    return parse


cell_arg = pair_arg(int, "integers")
point_arg = pair_arg(float, "numbers")


def build_parser():
    """The options: one per PlannerConfig field (with its default and help), then the app's own."""
    import argparse
    from pathlib import Path

    from mnhs_taichi.config import options
    from mnhs_taichi.runtime import ARCHES
    from mnhs_taichi.sim.config import REPLANNERS

    class Parser(argparse.ArgumentParser):
        def error(self, message):
            raise BadInput(message)

    p = Parser(prog="app.py", description="EA + Multi-Neuron Heuristic Search path planner (Kala et al.) "
               "with Taichi line of sight and a Rerun recording.", epilog=__doc__.split("\n", 2)[2].strip(),
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--map", metavar="FILE", help="map image (PNG/JPG/BMP/PGM/TIFF), Moving AI .map, ROS .yaml or a "
                   "numpy .npy grid (bool or 0/255); a bare name not in this folder is one of the shipped example "
                   "maps (maps/, installed with the package)")
    sim = p.add_argument_group("moving obstacles (instead of --map)")
    sim.add_argument("--scenario", type=Path, metavar="FILE.toml", help="run a dynamic scenario (TOML, SPEC \"Dynamic scenarios\"): "
                     "the robot drives it, re-planning as the obstacles move; --seed other than the "
                     "scenario's also shifts the obstacles' phases; a bare name not in this folder is a "
                     "shipped scenario (maps/scenarios/)")
    sim.add_argument("--metrics", type=Path, metavar="FILE.json", help="with --scenario: write the run's metrics to FILE.json")
    sim.add_argument("--replan", choices=REPLANNERS, default="warm",
                     help="with --scenario: warm (one planner kept all run long, default), scratch (a new "
                     "planner at every re-plan), grid (grid A* from the robot's cell) or dstar (D* Lite, "
                     "kept all run long)")
    planner = p.add_argument_group("planner (PlannerConfig)")
    for name, kind, default, text, choices in options():
        flag = "--" + name.replace("_", "-")
        if kind is bool:
            planner.add_argument(flag, action=argparse.BooleanOptionalAction, default=default,
                                 help=f"{text} (default: {'on' if default else 'off'})")
        else:
            paper = f"(paper: {default})"
            text = text.replace(paper, f"(default: {default}, the paper's)") if paper in text else f"{text} (default: {default})"
            planner.add_argument(flag, type=kind, default=default, choices=choices, metavar=None if choices else "N",
                                 help=text)
    p.add_argument("--seed", type=int, metavar="N", help="random seed (>= 0, default 0; a scenario's own); the same seed "
                   "gives the same path")
    p.add_argument("--start", type=cell_arg, metavar="X,Y", help="start cell X,Y (column,row); default: the free cell "
                   "nearest the top-left corner")
    p.add_argument("--goal", type=cell_arg, metavar="X,Y", help="goal cell X,Y; default: the free cell nearest the "
                   "bottom-right corner")
    p.add_argument("--unknown", choices=("blocked", "free"), default="blocked",
                   help="may the planner cross unknown space (ROS maps, mid-grey pixels)? (default: blocked)")
    metres = p.add_argument_group("metres (maps with a scale: ROS map_server .yaml)")
    metres.add_argument("--start-m", type=point_arg, metavar="X,Y", help="start X,Y in metres in the map frame")
    metres.add_argument("--goal-m", type=point_arg, metavar="X,Y", help="goal X,Y in metres in the map frame")
    metres.add_argument("--radius-m", type=float, metavar="M", help="robot radius in metres (instead of --radius)")
    metres.add_argument("--speed-m", type=float, metavar="M/S", help="robot speed for the replay in m/s (instead of --speed)")
    p.add_argument("--path-out", type=Path, metavar="FILE", help="write the reported path to FILE.json, FILE.csv or FILE.yaml "
                   "(a nav_msgs/Path)")
    p.add_argument("--arch", choices=ARCHES, default="cpu", help="Taichi backend (default: cpu; gpu falls back to the CPU)")
    p.add_argument("--png", type=Path, metavar="FILE.png", help="also draw the map and the path (with --scenario: "
                   "the trajectory and the obstacles' routes) to a picture, no Rerun needed")
    p.add_argument("--out", type=Path, metavar="FILE.rrd", help="recording file (default: recordings/<map name>.rrd "
                   "in the current folder; <map name>-exact.rrd and -mnhs.rrd for those planners)")
    p.add_argument("--open", action="store_true", help="open the recording in the Rerun viewer")
    p.add_argument("--speed", type=float, default=200.0, metavar="PX/S", help="robot speed for the replay, px/s (default: 200)")
    p.add_argument("--invert", action="store_true", help="dark pixels are free, light are obstacles")
    p.add_argument("--quiet", action="store_true", help="no progress and no summary")
    return p


def options_markdown() -> str:
    """``docs/options.md``: every option of the parser as tables (a test keeps the file equal to this;
    ``python app.py --options-markdown > docs/options.md`` writes it)."""
    from mnhs_taichi.output.options import parser_markdown

    return parser_markdown(build_parser(), "Options of `app.py`", [
        "Made from the command's own parser (`python app.py --options-markdown`); `python app.py --help`",
        "prints the same. [usage.md](usage.md) says how they work together."], skip=("help", "options_markdown"))


class BadInput(Exception):
    """Raised for anything the user must fix; the message is one line."""


def joined_values(argv: list[str]) -> list[str]:
    """``--start -1,5`` as ``--start=-1,5``, so a negative cell is a value, not an option."""
    out, k = [], 0
    while k < len(argv):
        if argv[k] in VALUE_OPTIONS and k + 1 < len(argv):
            out.append(f"{argv[k]}={argv[k + 1]}")
            k += 2
        else:
            out.append(argv[k])
            k += 1
    return out


def prepare(args):
    """Everything that can be wrong with the input, checked before Taichi starts: the config, the
    map, the endpoints (by the planner itself), the output file."""
    import dataclasses
    import math

    from mnhs_taichi import PlannerConfig, load_map
    from mnhs_taichi.maps import locate
    from mnhs_taichi.output import pathfile
    from mnhs_taichi.output.files import check_target
    from mnhs_taichi.planners import make_planner

    grid_map = load_map(locate(args.map), invert=args.invert, unknown=args.unknown)
    in_metres(args, grid_map)
    config = PlannerConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(PlannerConfig)})
    args.seed = 0 if args.seed is None else args.seed
    if args.seed < 0:
        raise BadInput(f"--seed must be an integer >= 0, got {args.seed}")
    low, high = SPEED_RANGE
    if not (math.isfinite(args.speed) and low <= args.speed <= high):
        if args.speed_m is not None:
            scale = grid_map.resolution
            raise BadInput(f"--speed-m must be a number of m/s in [{low * scale:g}, {high * scale:g}] on this map, "
                           f"got {args.speed_m:g}")
        raise BadInput(f"--speed must be a number of px/s in [{low:g}, {high:g}], got {args.speed:g}")
    if args.path_out is not None:
        pathfile.check_target(args.path_out, grid_map.has_scale)
    if args.png is not None:
        check_target("--png", args.png, (".png",), "a picture")
    problem = exact_endpoints(args, grid_map, config)
    planner = make_planner(problem, args.start, args.goal, config, seed=args.seed)
    out = check_target("--out", args.out or default_recording(grid_map.name, "" if config.planner == "ea" else config.planner),
                       (".rrd",), "a recording")
    return grid_map, config, planner, out


def exact_endpoints(args, grid_map, config):
    """The map, or with metre endpoints, the problem between those very points (checked as their
    cells are; the exact and grid planners search between the cells' centres and join them)."""
    points = {name: getattr(args, f"{name}_px", None) for name in ("start", "goal")}
    if all(p is None for p in points.values()):
        return grid_map
    from mnhs_taichi import Problem

    problem = Problem.build(grid_map, config.radius, args.start, args.goal)
    if points["start"] is not None:
        problem = problem.moved(points["start"])
    if points["goal"] is not None:
        problem = problem.retargeted(points["goal"])
    args.start, args.goal = None, None   # the problem has them
    return problem


def default_recording(name: str, variant: str):
    """``recordings/<name>.rrd`` in the current folder (made if missing: called once the rest of the
    input has passed), ``<name>-<variant>.rrd`` for another planner or re-planner than the default,
    so their runs never overwrite each other's."""
    from pathlib import Path

    folder = Path("recordings")
    folder.mkdir(exist_ok=True)
    return folder / (f"{name}-{variant}.rrd" if variant else f"{name}.rrd")


def in_metres(args, grid_map) -> None:
    """Turn the metre options into the px ones (in ``args``), or say why they cannot be used."""
    import math

    given = [name for name in ("start_m", "goal_m", "radius_m", "speed_m") if getattr(args, name) is not None]
    if given and not grid_map.has_scale:
        raise BadInput(f"--{given[0].replace('_', '-')} needs a map with a scale (a ROS map_server .yaml); "
                       f"{grid_map.name} has none")
    for name, px_name in (("start_m", "start"), ("goal_m", "goal")):
        point = getattr(args, name)
        if point is None:
            continue
        if getattr(args, px_name) is not None:
            raise BadInput(f"--{px_name} and --{px_name}-m name the same point: give one")
        setattr(args, px_name, grid_map.world_cell(point, f"--{px_name}-m"))
        setattr(args, f"{px_name}_px", grid_map.to_pixels([point])[0])   # the point itself, for the fused planner
    if args.radius_m is not None and args.radius:
        raise BadInput("--radius and --radius-m give the same radius: give one")
    for name, px_name, unit in (("radius_m", "radius", "m"), ("speed_m", "speed", "m/s")):
        value = getattr(args, name)
        if value is None:
            continue
        if not (math.isfinite(value) and value >= 0):
            raise BadInput(f"--{name.replace('_', '-')} must be a finite number of {unit} >= 0, got {value:g}")
        setattr(args, px_name, value / grid_map.resolution)


def open_viewer(out) -> None:
    """Start the Rerun viewer on the recording, or say in one line why it cannot start here."""
    import subprocess

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print(f"app.py: --open: no display here; open it elsewhere with: python -m rerun {out}", file=sys.stderr)
        return
    subprocess.Popen([sys.executable, "-m", "rerun", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def planned(args, config, planner, recorder, interrupted: list):
    """Start the backend, run the planner into ``recorder`` and close it: ``(result, arch)``, or
    ``(None, None)`` once a backend error has been reported."""
    from mnhs_taichi.runtime import BackendError

    if interrupted:
        raise KeyboardInterrupt
    try:
        import mnhs_taichi
        from mnhs_taichi.runtime import BackendWarning

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", BackendWarning)
            if config.planner == "mnhs" and config.alpha > 1:
                arch = "none (grid search in Python: more than one neuron)"
            elif not planner.reachable:
                arch = "none (start and goal are not connected)"
            else:
                arch = mnhs_taichi.init(args.arch)
                if config.planner == "exact":
                    from mnhs_taichi.runtime import supports_int64

                    if not supports_int64():
                        raise BackendError(f"--planner exact needs 64-bit integers in kernels, which {arch} "
                                           "lacks (shaderInt64): use --arch cpu")
        for warning in caught:
            if issubclass(warning.category, BackendWarning):
                print(f"app.py: warning: {warning.message}", file=sys.stderr)
    except (BackendError, ValueError) as error:
        print(f"app.py: error: {error}", file=sys.stderr)
        return None, None
    from mnhs_taichi.events import Observers
    from mnhs_taichi.output.progress import Progress

    recorder.context["arch"] = arch
    progress = Progress(config.generations, enabled=not args.quiet and sys.stderr.isatty())
    try:
        planner.observer = Observers(recorder, progress)
        result = planner.run(should_stop=lambda: bool(interrupted))
    finally:
        progress.close()
    recorder.close()
    return result, arch


def run(argv, interrupted: list) -> int:
    """The run itself; ``interrupted`` becomes non-empty at the first Ctrl-C (see :func:`main`)."""
    from mnhs_taichi import EndpointError, MapError
    from mnhs_taichi.errors import ScenarioError
    from mnhs_taichi.output.files import OutputError
    from mnhs_taichi.output.pathfile import PathFileError
    from mnhs_taichi.output.recording import RecordingError, RerunRecorder

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv == ["--options-markdown"]:
        print(options_markdown())
        return EXIT_FOUND
    try:
        args = build_parser().parse_args(joined_values(argv))
        if args.scenario is not None or args.metrics is not None:
            scenario = prepare_scenario(args, argv)
        elif args.map is None:
            raise BadInput("one of --map or --scenario is required")
        else:
            scenario = None
            grid_map, config, planner, out = prepare(args)
            recorder = RerunRecorder(out, speed=args.speed)
    except (BadInput, MapError, EndpointError, RecordingError, PathFileError, ScenarioError, OutputError,
            ValueError) as error:
        print(f"app.py: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if scenario is not None:
        return run_scenario(args, *scenario, interrupted)
    try:
        result, arch = planned(args, config, planner, recorder, interrupted)
    except BaseException:   # a second Ctrl-C included: the half-written recording goes, an older one stays
        recorder.abort()
        raise
    if result is None:
        recorder.abort()
        return EXIT_BAD_INPUT
    from mnhs_taichi.events import PlanStatus

    if args.path_out is not None:
        from mnhs_taichi.output import pathfile

        pathfile.write(args.path_out, result, grid_map)
    if args.png is not None:
        from mnhs_taichi.output.picture import plan_picture, write_png

        write_png(args.png, plan_picture(planner.problem, result.path))
    if not args.quiet:
        from mnhs_taichi.output.summary import summary

        print(summary(grid_map, result, arch, out, args.path_out))
    if args.open:
        open_viewer(out)
    if result.status is PlanStatus.INTERRUPTED:
        return EXIT_INTERRUPTED
    return EXIT_FOUND if result.feasible else EXIT_NO_PATH


def prepare_scenario(args, argv: list[str]):
    """A --scenario run's input, checked before Taichi starts: the file, its map, its start and goal
    for the robot's radius, the output files. ``(scenario, grid_map, out, recorder)``."""

    from mnhs_taichi import Problem, load_map
    from mnhs_taichi.config import options
    from mnhs_taichi.maps import MAPS
    from mnhs_taichi.output.files import check_target
    from mnhs_taichi.output.recording import SimRecorder
    from mnhs_taichi.sim import Simulation
    from mnhs_taichi.sim.scenario import load_scenario

    if args.scenario is None:
        raise BadInput("--metrics needs --scenario")
    if args.map is not None:
        raise BadInput("--map and --scenario cannot be used together (the scenario names its map)")
    flags = {"--" + name.replace("_", "-") for name, *_ in options()}
    flags |= {"--no-" + flag[2:] for flag in flags} | {"--start", "--goal", "--path-out", "--start-m", "--goal-m",
                                                       "--radius-m", "--speed-m", "--speed", "--invert", "--unknown"}
    given = sorted({word.split("=")[0] for word in argv} & flags)
    if given:
        raise BadInput(f"{given[0]}: not used with --scenario (the scenario sets the robot, the simulator the planner)")
    if args.seed is not None and args.seed < 0:
        raise BadInput(f"--seed must be an integer >= 0, got {args.seed}")
    scenario = load_scenario(args.scenario)
    problem = Problem.build(load_map(scenario.map_path(MAPS)), scenario.robot.radius, scenario.start, scenario.goal)
    # The run itself, not started: it checks the scenario against its map and tick (for this seed's traffic).
    simulation = Simulation(scenario, replanner=args.replan, seed=args.seed, problem=problem)
    if not problem.reachable:
        raise BadInput(f"{args.scenario}: start and goal are not connected on the map (robot radius "
                       f"{scenario.robot.radius:g})")
    if args.metrics is not None:
        check_target("--metrics", args.metrics, (".json",), "a metrics file")
    if args.png is not None:
        check_target("--png", args.png, (".png",), "a picture")
    out = check_target("--out", args.out or default_recording(scenario.name, "" if args.replan == "warm" else args.replan),
                       (".rrd",), "a recording")
    return simulation, out, SimRecorder(out, context={"replan": args.replan})


def run_scenario(args, simulation, out, recorder, interrupted: list) -> int:
    """Drive the scenario into the recording, write the metrics, say how it went."""
    try:
        import mnhs_taichi
        from mnhs_taichi.sim import static_optimum

        if interrupted:
            raise KeyboardInterrupt
        recorder.context["arch"] = mnhs_taichi.init(args.arch)
        from mnhs_taichi.events import Observers
        from mnhs_taichi.output.progress import SimProgress

        progress = SimProgress(enabled=not args.quiet and sys.stderr.isatty())
        simulation.observer = Observers(recorder, progress)
        simulation.lower_bound = static_optimum(simulation.problem)
        try:
            result = simulation.run(should_stop=lambda: bool(interrupted))
        finally:
            progress.close()
        recorder.close()
    except BaseException:   # a second Ctrl-C included: the half-written recording goes
        recorder.abort()
        raise
    if args.metrics is not None:
        from mnhs_taichi.output.files import write_atomic

        write_atomic(args.metrics, result.to_json())
    if args.png is not None:
        from mnhs_taichi.output.picture import sim_picture, write_png

        write_png(args.png, sim_picture(simulation.problem, result.scenario, result.trajectory))
    if not args.quiet:
        from mnhs_taichi.output.summary import sim_summary

        print(sim_summary(result, result.metrics(), out, args.metrics))
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_FOUND if result.reached and not result.contacts else EXIT_NO_PATH


STOPPING = "app.py: stopping; Ctrl-C again to quit at once, without a recording\n"


def main(argv=None) -> int:
    # Before anything is imported, a first Ctrl-C only raises a flag, polled between the stages: an
    # exception raised inside an import or Taichi's start-up can be swallowed there (Python ignores
    # exceptions in weakref callbacks, for one). A second Ctrl-C raises KeyboardInterrupt at once.
    interrupted = []

    def on_interrupt(signum, frame):
        interrupted.append(signum)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        # Straight to the file descriptor: the handler may run inside a print to sys.stderr, and
        # a buffered stream refuses a write from within its own write.
        os.write(2, ("\n" if sys.stderr.isatty() else "").encode() + STOPPING.encode())

    previous = signal.signal(signal.SIGINT, on_interrupt)
    try:
        return run(argv, interrupted)
    except KeyboardInterrupt:
        print("app.py: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:   # the reader of stdout went away (| head): end quietly, as a pipe's writer does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_CLOSED_PIPE
    finally:
        signal.signal(signal.SIGINT, previous)


if __name__ == "__main__":
    try:
        status = main()
    except KeyboardInterrupt:  # between main() returning and here
        status = EXIT_INTERRUPTED
    # The run is over and has said so: a Ctrl-C from now on would only cut the interpreter's own
    # shutdown short (exit -2, or a traceback from the threading module), so it is ignored.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(status)
