"""The simulator's tuning constants in one frozen dataclass (SPEC, "Dynamic scenarios")."""

import math
from dataclasses import dataclass, field, fields

from mnhs_taichi.config import ConfigError, PlannerConfig

REPLANNERS = ("warm", "scratch", "grid", "dstar")   # --replan: sim/replanners.py, one class each

# The first plan's (and a scratch re-plan's). One graph per individual (legs=False): the warm
# re-plan hands the plan it drives back with Planner.suggest, which the leg-wise EA does not take.
# No exact polish: it can take most of a second on a large map, far beyond a re-plan's budget; no
# early stop: a re-plan runs the generations it is given.
SIM_PLANNER = PlannerConfig(population=25, generations=20, beta=8, alpha=1, legs=False, polish=0.0, stall=0)


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """How the robot re-plans and drives; times s, lengths px.

    ``planner``: the planner of the first plan and of every re-plan (its radius is set to the
    robot's)."""

    replan_every: float = 0.25      # between two steady re-plans
    horizon: float = 1.0            # of the plan ahead that must stay out of the obstacles' zones
    min_gap: float = 0.1            # a blocked plan is re-planned at most this often
    lookahead: float = 1.0          # the controller looks ahead, obstacles held at their sensed velocity
    safety: float = 0.5             # the controller keeps this from where an obstacle can be
    margin: float = 1.0             # added to every zone
    headings: int = 16              # directions of a step aside
    detours: int = 4                # detoured copies of the plan handed to a warm re-plan
    warm_generations: int = 1       # generations of a warm re-plan
    reseed_after: int = 8           # warm re-plans in a row without a path before one may search for a seed
    detour_slack: float = 0.05      # a re-plan's path this much longer than the plan's rest is left...
    patience: float = 2.0           # ...while the block is beyond the horizon, and this long once within it
    planner: PlannerConfig = field(default_factory=lambda: SIM_PLANNER)

    def __post_init__(self):
        problems = []
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "planner":
                if not isinstance(value, PlannerConfig):
                    problems.append(f"planner must be a PlannerConfig, got {type(value).__name__}")
            elif f.type in (int, "int"):
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    problems.append(f"{f.name} must be an integer >= 1, got {value!r}")
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0) or (value == 0 and f.name in ("replan_every", "horizon")):
                problems.append(f"{f.name} must be a finite number >= 0 (> 0 for replan_every and horizon), "
                                f"got {value!r}")
        if problems:
            raise ConfigError("; ".join(problems))
