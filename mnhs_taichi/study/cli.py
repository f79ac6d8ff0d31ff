"""``python -m mnhs_taichi.study``: the command line of the alpha/beta study.

Exit status: 0 the study holds its trials and the results are written; 1 a worker failed;
2 bad arguments (one line on stderr); 130 interrupted (the trials that finished are kept, and the
results of those are written; the same command resumes); 141 stdout closed early (| head).
"""

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from mnhs_taichi.output.files import OutputError, check_target

EXIT_OK, EXIT_WORKER_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_CLOSED_PIPE = 0, 1, 2, 130, 141
DEFAULT_TRIALS, DEFAULT_SEEDS = 24, 5


class BadInput(ValueError):
    """A bad argument; the message is one line."""


def build_parser() -> argparse.ArgumentParser:
    from mnhs_taichi.study.problems import FAMILIES

    class Parser(argparse.ArgumentParser):
        def error(self, message):
            raise BadInput(message)

    p = Parser(prog="python -m mnhs_taichi.study",
               description="Study the planner's alpha, beta, population, generations, crossover and mutation "
                           "on map families, with Optuna: quality (length / exact optimum) against time.")
    p.add_argument("--maps", nargs="+", metavar="NAME", help=f"families ({', '.join(FAMILIES)}), study map names or map files (default: every family)")
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, help=f"seeds per problem (default {DEFAULT_SEEDS})")
    p.add_argument("--trials", type=int, help=f"trials the study holds when done (default {DEFAULT_TRIALS}; "
                   "with --grid: every cell)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes on this machine (default 1)")
    p.add_argument("--storage", help="the storage every worker shares: an Optuna RDB URL such as "
                   "postgresql://user:pw@host/db, or a journal file path (default: OUT/study.log); "
                   "sqlite:/// URLs suit one worker only")
    p.add_argument("--name", help="study name (default: 'default', or 'grid' with --grid)")
    p.add_argument("--out", type=Path, help="results folder (default: studies/NAME/)")
    p.add_argument("--grid", action="store_true", help="the plain alpha x beta grid, the rest at the paper's values")
    p.add_argument("--seed", type=int, help="the sampler's seed: with --jobs 1 the same seed gives the same trials "
                   "(default: every worker draws its own, so commands on other machines never sample alike)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _check(args) -> None:
    for name, low in (("seeds", 1), ("trials", 1), ("jobs", 1), ("seed", 0)):
        value = getattr(args, name)
        if value is not None and value < low:
            raise BadInput(f"--{name} must be >= {low}, got {value}")
    if args.name is not None and (not args.name or "/" in args.name or args.name.startswith(".")):
        raise BadInput(f"--name must be a plain name (no '/', not starting with '.'), got {args.name!r}")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise BadInput(f"--out {args.out}: exists and is not a folder")


def _bar(total: int, what: str, quiet: bool):
    """A progress bar on stderr (off with --quiet or when stderr is not a terminal)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=what, unit="trial" if what.startswith("study") else "problem",
                file=sys.stderr, dynamic_ncols=True, disable=quiet or not sys.stderr.isatty())


def answer_ctrl_c() -> None:
    """Ctrl-C raises KeyboardInterrupt here, even when this process was started with SIGINT ignored
    (a background job of a shell without job control, some CI runners): Python installs its own
    handler only where the parent left SIGINT alone."""
    import signal

    signal.signal(signal.SIGINT, signal.default_int_handler)


def worker_main(settings, worker: int, claim) -> None:
    """A worker process: its trials, and on failure one line on stderr and exit status 1."""
    from mnhs_taichi.study import runner

    answer_ctrl_c()
    try:
        runner.work(settings, worker, claim)
    except KeyboardInterrupt:
        sys.exit(EXIT_INTERRUPTED)
    except Exception as error:  # noqa: BLE001  (one line to the terminal, not a traceback)
        print(f"study worker {worker}: {type(error).__name__}: {error}", file=sys.stderr)
        sys.exit(EXIT_WORKER_FAILED)


def main(argv=None) -> int:
    answer_ctrl_c()
    try:
        args = build_parser().parse_args(argv)
        _check(args)
        return _study(args)
    except BadInput as error:
        print(f"study: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("study: interrupted; run the same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:   # the reader of stdout went away (| head): end quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_CLOSED_PIPE


def _study(args) -> int:
    from optuna.trial import TrialState

    from mnhs_taichi.study import problems as catalogue
    from mnhs_taichi.study import runner, space

    try:
        problems = catalogue.select(args.maps)
    except catalogue.ProblemError as error:
        raise BadInput(str(error)) from None
    name = args.name or ("grid" if args.grid else "default")
    out = args.out or Path("studies") / name
    try:   # the results folder must take files before any trial runs
        out.mkdir(parents=True, exist_ok=True)
        check_target("--out", out / "summary.md", (".md",), "a results folder")
    except (OSError, OutputError) as error:
        raise BadInput(f"--out {out}: cannot be written ({getattr(error, 'strerror', None) or error})") from None
    cells = len(space.GRID["alpha"]) * len(space.GRID["beta"])
    trials = args.trials or (cells if args.grid else DEFAULT_TRIALS)
    if args.grid and trials > cells:
        raise BadInput(f"--trials {trials}: the grid has {cells} cells")
    storage = args.storage or str(out / "study.log")

    settings = runner.Settings(name=name, storage=storage, problems=tuple(problems), optima={},
                               seeds=args.seeds, trials=trials, grid=args.grid, sampler_seed=args.seed)
    try:
        study = runner.load(settings)
    except Exception as error:  # noqa: BLE001  (a URL Optuna cannot open: its driver, host or database)
        raise BadInput(f"--storage {storage}: {type(error).__name__}: {str(error).splitlines()[0]}") from None
    made = study.user_attrs.get("setup")
    if made is None and (out / "summary.md").exists():
        # A new storage beside results already there (shipped ones, or another study's): keep them.
        raise BadInput(f"--out {out} holds the results of another study; pick another --name or --out "
                       "(or --storage of that study to resume it)")
    if made is None:
        study.set_user_attr("setup", settings.setup())
    elif made != settings.setup():
        raise BadInput(f"study {name!r} in {storage} was made with other maps, seeds or mode ({made}); "
                       "pick another --name or --out")

    from mnhs_taichi import runtime

    runtime.init("cpu", threads=1)
    from mnhs_taichi.errors import EndpointError, MapError

    try:
        with _bar(len(problems), "exact optima", args.quiet) as progress:
            optima = catalogue.optima(problems, out / "optima.json", catalogue.Maps(),
                                      progress=lambda problem: progress.update(1))
    except (catalogue.ProblemError, MapError, EndpointError) as error:
        raise BadInput(str(error)) from None
    settings = dataclasses.replace(settings, optima=optima)
    remaining = runner.prepare(study, settings)
    failed = 0
    with _bar(trials, f"study {name}", args.quiet) as progress:
        done = runner.count(study, (TrialState.COMPLETE,))
        progress.update(done)

        def advance(now: int) -> None:
            progress.update(max(0, now - progress.n))

        interrupted = False
        try:
            if remaining:
                failed = runner.run(settings, remaining, args.jobs, advance, worker_main)
        except KeyboardInterrupt:
            interrupted = True
    from mnhs_taichi.study import report

    summary = report.write(study, out, args.grid)
    complete = runner.count(study, (TrialState.COMPLETE,))
    print(f"study {name}: {complete} of {report.plural(trials, 'trial')} complete, "
          f"{report.plural(len(problems), 'problem')} x {report.plural(args.seeds, 'seed')}; "
          f"results in {out}{os.sep}")
    for family, entry in summary.items():
        chosen = entry["recommended"]["families"][family]
        print(f"  {family}: recommended {report.setting(entry['recommended'])}: length / optimum "
              f"{chosen['ratio']:.6f}, {chosen['time_s']:.2f} s"
              + (", beats the paper's values" if entry["beats"] else ""))
    if interrupted:
        raise KeyboardInterrupt
    if failed:
        print(f"study: error: {failed} worker(s) failed (their messages are above)", file=sys.stderr)
        return EXIT_WORKER_FAILED
    return EXIT_OK
