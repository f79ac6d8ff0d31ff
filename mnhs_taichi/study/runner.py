"""Running a study on Optuna: the objective (one config on every problem and seed), the storage (a
journal file by default, or any Optuna RDB URL shared by workers on many machines) and the worker
processes.

A trial plans every problem with seeds ``0..K-1`` (the same seeds for every trial, so trials
differ by their parameters only) and returns two objectives, both minimised: the mean over
families of the mean ``length / exact optimum``, and the mean over families of the mean planning
time in seconds. Every run goes into the trial's ``runs`` user attribute, so the storage alone
holds the whole study; the report is made from it.
"""

import math
import multiprocessing
import time
from dataclasses import dataclass
from pathlib import Path

import optuna
from optuna.trial import TrialState

from mnhs_taichi.study import space
from mnhs_taichi.study.problems import Maps, Case

FAILED_RATIO = 2.0      # a run without a path counts as twice the optimum in the quality objective
DIRECTIONS = ("minimize", "minimize")
OBJECTIVES = ("quality", "time_s")


@dataclass(frozen=True)
class Settings:
    """What every worker needs; plain data, so it crosses to a spawned process."""

    name: str
    storage: str
    problems: tuple[Case, ...]
    optima: dict
    seeds: int
    trials: int
    grid: bool
    sampler_seed: int | None = None   # None: every worker draws its own (several commands on one storage)

    def setup(self) -> dict:
        """What a study is made of; resuming it with other settings would mix two studies."""
        return {"problems": [p.name for p in self.problems], "seeds": self.seeds, "grid": self.grid}


CREATE_TRIES = 8   # commands started together on a fresh database race on Optuna's table creation


def rdb_url(storage: str) -> str:
    """The URL SQLAlchemy is given: ``postgresql://`` and ``postgresql+psycopg2://`` both on psycopg 3,
    the driver the ``postgres`` extra installs."""
    for prefix in ("postgresql+psycopg2://", "postgres://"):
        if storage.startswith(prefix):
            return "postgresql+psycopg://" + storage[len(prefix):]
    if storage.startswith("postgresql://"):
        return "postgresql+psycopg://" + storage[len("postgresql://"):]
    return storage


def open_storage(storage: str):
    """An RDB URL (``sqlite:///...``, ``postgresql://...``, ``mysql://...``) or a journal file path.

    Optuna creates its tables when a storage first opens a database; two commands doing that at the
    same moment collide in PostgreSQL's catalogue (a duplicate key in ``pg_type``), so the creation
    is tried again, after a short random wait, until one of them has made the tables."""
    if "://" in storage:
        import random

        import sqlalchemy.exc

        url = rdb_url(storage)
        if url.startswith("postgresql+psycopg://"):
            try:
                import psycopg  # noqa: F401
            except ImportError:
                raise ImportError("PostgreSQL needs its driver: pip install -e '.[study,postgres]'") from None
        kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else None
        for attempt in range(CREATE_TRIES):
            try:
                return optuna.storages.RDBStorage(url, engine_kwargs=kwargs)
            except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
                if attempt == CREATE_TRIES - 1:
                    raise
                time.sleep(random.uniform(0.05, 0.5))
    Path(storage).parent.mkdir(parents=True, exist_ok=True)
    return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))


def sampler(settings: Settings, worker: int):
    """The grid sampler over :data:`space.GRID`, or multi-objective TPE. Worker k of a command run
    with a sampler seed S samples with seed S + k (one worker with one seed: the same trials every
    time); without one, every worker draws a seed of its own from the OS, so commands started on
    other machines against one storage never sample alike."""
    import secrets

    seed = secrets.randbits(31) if settings.sampler_seed is None else settings.sampler_seed + worker
    if settings.grid:
        return optuna.samplers.GridSampler(space.GRID, seed=seed)
    return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True, n_startup_trials=8)


def load(settings: Settings, worker: int = 0) -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.ERROR)   # a failed trial is reported in one line, by us
    return optuna.create_study(study_name=settings.name, storage=open_storage(settings.storage),
                               directions=list(DIRECTIONS), sampler=sampler(settings, worker),
                               load_if_exists=True)


def evaluate(config, settings: Settings, maps: Maps) -> list[dict]:
    """Every problem x seed planned with ``config``: one dict a run."""
    from mnhs_taichi import plan

    runs = []
    for problem in settings.problems:
        grid_map = maps(problem.map_file)
        optimum = settings.optima[problem.name]
        for seed in range(settings.seeds):
            t0 = time.perf_counter()
            result = plan(grid_map, problem.start, problem.goal, config, seed=seed)
            seconds = time.perf_counter() - t0
            found = bool(result.feasible)
            runs.append({
                "family": problem.family, "problem": problem.name, "seed": seed, "found": found,
                "length": result.length if found else None, "optimum": optimum,
                "ratio": result.length / optimum if found else None,
                "ea_ratio": None if math.isnan(result.ea_length) else result.ea_length / optimum,
                "fallback": found and math.isnan(result.ea_length), "time_s": seconds,
            })
    return runs


def families(runs: list[dict]) -> dict[str, dict]:
    """Per family: mean ratio (a failed run as :data:`FAILED_RATIO`), mean time, fallback and
    failure shares, and the mean ratio of the EA's own best path before refinement (over the runs
    that had one; nan when none did)."""
    out: dict[str, dict] = {}
    for family in dict.fromkeys(run["family"] for run in runs):
        mine = [run for run in runs if run["family"] == family]
        out[family] = {
            "ratio": sum(run["ratio"] if run["found"] else FAILED_RATIO for run in mine) / len(mine),
            "time_s": sum(run["time_s"] for run in mine) / len(mine),
            "fallback": sum(run["fallback"] for run in mine) / len(mine),
            "failed": sum(not run["found"] for run in mine) / len(mine),
            "ea_ratio": mean([run["ea_ratio"] for run in mine if run["ea_ratio"] is not None]),
        }
    return out


def mean(values: list[float]) -> float:
    """The mean of the values that are numbers (nan when none is)."""
    kept = [v for v in values if not math.isnan(v)]
    return sum(kept) / len(kept) if kept else math.nan


def objective(trial: optuna.Trial, settings: Settings, maps: Maps) -> tuple[float, float]:
    runs = evaluate(space.suggest(trial, settings.grid), settings, maps)
    trial.set_user_attr("runs", runs)
    summary = families(runs)
    return (sum(s["ratio"] for s in summary.values()) / len(summary),
            sum(s["time_s"] for s in summary.values()) / len(summary))


def _params_of(trial) -> dict:
    return dict(trial.system_attrs.get("fixed_params", trial.params))


def prepare(study: optuna.Study, settings: Settings) -> int:
    """Queue the trials the study must run first (the paper's values; every grid cell not yet
    done) and return how many trials this command still runs."""
    alive = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
    have = [_params_of(t) for t in study.get_trials(deepcopy=False, states=alive)]
    if settings.grid:
        paper = space.paper_params()
        cells = [{"alpha": a, "beta": b} for a in space.GRID["alpha"] for b in space.GRID["beta"]]
        cells.sort(key=lambda c: c != {"alpha": paper["alpha"], "beta": paper["beta"]})
        wanted = cells[:settings.trials]
    else:
        wanted = [space.paper_params()]
    for params in wanted:
        if not any(all(done.get(k) == v for k, v in params.items()) for done in have):
            study.enqueue_trial(params)
    return max(0, settings.trials - count(study, (TrialState.COMPLETE,)))


def count(study: optuna.Study, states) -> int:
    return len(study.get_trials(deepcopy=False, states=states))


def work(settings: Settings, worker: int, claim, on_trial=None) -> None:
    """Run trials while ``claim()`` grants one, stopping early once the study holds
    ``settings.trials`` complete or running ones (other machines on the same storage count too)."""
    from mnhs_taichi import runtime

    runtime.init("cpu", threads=1)
    study = load(settings, worker)
    maps = Maps()
    mine: list[int] = []

    def one(trial):
        mine.append(trial.number)
        return objective(trial, settings, maps)

    try:
        while count(study, (TrialState.COMPLETE, TrialState.RUNNING)) < settings.trials and claim():
            study.optimize(one, n_trials=1)
            if on_trial is not None:
                on_trial()
    except KeyboardInterrupt:
        # Optuna fails the trial it was running, unless the interrupt came while it was recording it.
        if mine and study.get_trials(deepcopy=False)[mine[-1]].state == TrialState.RUNNING:
            study.tell(mine[-1], state=TrialState.FAIL)
        raise


class Claims:
    """``total`` trials handed out one at a time to the workers of one machine, so that a worker
    that finishes early takes the next one and none is run twice."""

    def __init__(self, context, total: int):
        self.total = total
        self.given = context.Value("i", 0)

    def __call__(self) -> bool:
        with self.given.get_lock():
            if self.given.value >= self.total:
                return False
            self.given.value += 1
            return True


def run(settings: Settings, remaining: int, jobs: int, progress, entry) -> int:
    """Run ``remaining`` trials on ``jobs`` processes (in this one when 1); ``progress(done)`` is
    called as trials finish. ``entry(settings, worker, claim)`` is a worker process's main
    function (the command line's, which reports a failure in one line). Returns how many workers
    failed."""
    context = multiprocessing.get_context("spawn")   # Taichi's runtime does not survive a fork
    claim = Claims(context, remaining)
    study = load(settings)
    jobs = min(jobs, remaining)
    if jobs <= 1:
        work(settings, 0, claim, on_trial=lambda: progress(count(study, (TrialState.COMPLETE,))))
        return 0
    workers = [context.Process(target=entry, args=(settings, k, claim), daemon=True) for k in range(jobs)]
    for process in workers:
        process.start()
    try:
        while any(process.is_alive() for process in workers):
            time.sleep(1.0)
            progress(count(study, (TrialState.COMPLETE,)))
    finally:
        for process in workers:
            process.join(timeout=30)
            if process.is_alive():
                process.terminate()
    progress(count(study, (TrialState.COMPLETE,)))
    return sum(process.exitcode != 0 for process in workers)
