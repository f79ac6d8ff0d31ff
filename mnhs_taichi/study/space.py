"""What the study searches: alpha, beta, population, generations, crossover and mutation, their
ranges, the plain alpha x beta grid, and the paper's values (section VI), which every study
evaluates first so that its results can be compared with them.

Everything else is the planner's default (seeding, beta growth, refinement): the study measures
the planner a user runs, with the paper's knobs turned. One exception: one graph per individual
(``legs=False``), as in the paper. The leg-wise EA, on by default, cuts a route that needs more than
``beta`` waypoints into legs of its own size, so beta would stop being the knob the study turns.
"""

from dataclasses import replace

from mnhs_taichi.config import PlannerConfig

PARAMS = ("alpha", "beta", "population", "generations", "crossover", "mutation")
# Section VI of the paper; the rest of the config is the planner's default, but for the early stop:
# the study weighs the number of generations, so every one of them runs.
PAPER = replace(PlannerConfig(), alpha=2, beta=5, population=125, generations=100, crossover=0.78, mutation=0.06,
                legs=False, stall=0)

# name: (low, high, step or None, log)
RANGES = {
    "alpha": (1, 4, 1, False),
    "beta": (2, 24, 1, False),
    "population": (25, 200, 25, False),
    "generations": (20, 150, 10, False),
    "crossover": (0.5, 0.95, None, False),
    "mutation": (0.01, 0.2, None, True),
}

GRID = {"alpha": (1, 2, 3, 4), "beta": (3, 5, 8, 12, 16)}


def paper_params() -> dict:
    return {name: getattr(PAPER, name) for name in PARAMS}


def suggest(trial, grid: bool) -> PlannerConfig:
    """The trial's config: alpha and beta alone when ``grid`` (the grid sampler picks their values
    from :data:`GRID`; the rest stay at the paper's), else all six from :data:`RANGES`."""
    values = {}
    for name in GRID if grid else PARAMS:
        low, high, step, log = RANGES[name]
        if isinstance(low, int):
            values[name] = trial.suggest_int(name, low, high, step=step)
        else:
            values[name] = trial.suggest_float(name, low, high, log=log)
    return replace(PAPER, **values)
