"""Planner parameters in one place: their defaults (the paper's, section VI), their validation, and
the command-line options built from them.

Each field carries its help text in ``metadata["help"]`` (and ``metadata["choices"]`` where the
value is one of a few names), so ``app.py`` makes one option per field and cannot drift from here.
"""

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from mnhs_taichi.search.mnhs import STOPS

PLANNERS = ("ea", "mnhs", "exact")


class ConfigError(ValueError):
    """Planner parameters out of range; the message lists every problem on one line."""


def _param(default, help: str, **extra):
    return field(default=default, metadata={"help": help, **extra})


@dataclass(frozen=True, kw_only=True)
class PlannerConfig:
    """Planner parameters; the defaults are the paper's (section VI) where it has them.

    Integers accept numpy integers, numbers numpy floats; every field is checked and every problem
    reported together (:class:`ConfigError`).
    """

    alpha: int = _param(2, "MNHS neurons (paper: 2)")
    beta: int = _param(5, "waypoints per individual (paper: 5)")
    population: int = _param(125, "individuals per generation (paper: 125)")
    generations: int = _param(100, "generations (paper: 100)")
    stall: int = _param(15, "stop when the best path has not got shorter in this many generations (one graph "
                            "per individual), or at the first path in legs on a map without holes (0: run "
                            "every generation, as the paper)")
    elite: int = _param(2, "elite count, copied unchanged (paper: 2)")
    crossover: float = _param(0.78, "share of non-elite children made by crossover (paper: 0.78)")
    mutation: float = _param(0.06, "mutation rate: Gaussian scale as a share of the frame (paper: 0.06)")
    radius: float = _param(0.0, "robot radius in px; obstacles are grown by it (0: a point robot)")
    monotone: bool = _param(False, "keep only edges that go forward (paper IV-A: no moving back)")
    stop: str = _param("optimal", "MNHS stopping rule: optimal (neuron 1 takes the goal) or first",
                       choices=STOPS)
    planner: str = _param("ea", "ea: the fused EA + MNHS planner; mnhs: grid MNHS alone; exact: the exact any-angle optimum", choices=PLANNERS)
    seed_fraction: float = _param(0.2, "share of the first population seeded from a coarse-grid path "
                                       "(0: the paper's random start)")
    grow_beta: bool = _param(True, "let beta grow to fit the seed path's waypoints")
    beta_max: int = _param(64, "the most waypoints beta may grow to in one graph per individual")
    legs: bool = _param(True, "evolve a route that needs more waypoints than beta leg by leg, so any route is "
                              "held (off: one graph per individual, beta grown up to beta-max)")
    refine: bool = _param(True, "pull the final path taut with exact checks")
    polish: float = _param(32.0, "then take the exact optimum within this many px of it when shorter (the path "
                                 "may pass obstacles on their other side; 0: off; needs refine)")

    def __post_init__(self):
        problems = validate_config(asdict(self))
        if problems:
            raise ConfigError("; ".join(problems))


def validate_config(values: dict) -> list[str]:
    """Every problem with a set of PlannerConfig values, as one-line messages."""
    out: list[str] = []

    def integer(name, low) -> bool:
        v = values[name]
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or v < low:
            out.append(f"{name} must be an integer >= {low}, got {v!r}")
            return False
        return True

    def number(name) -> float | None:
        v = values[name]
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            return None
        return float(v)

    def fraction(name) -> None:
        v = number(name)
        if v is None or not 0.0 <= v <= 1.0:
            out.append(f"{name} must be in [0, 1], got {values[name]!r}")

    def boolean(name) -> None:
        if not isinstance(values[name], (bool, np.bool_)):
            out.append(f"{name} must be True or False, got {values[name]!r}")

    def choice(name, allowed) -> None:
        if values[name] not in allowed:
            out.append(f"{name} must be one of {', '.join(allowed)}, got {values[name]!r}")

    integer("alpha", 1)
    integer("beta", 1)
    population_ok = integer("population", 2)
    integer("generations", 1)
    integer("stall", 0)
    integer("beta_max", 1)
    if integer("elite", 0) and population_ok and values["elite"] >= values["population"]:
        out.append(f"elite must be in [0, population) = [0, {values['population']}), got {values['elite']}")
    for name in ("crossover", "mutation", "seed_fraction"):
        fraction(name)
    for name in ("radius", "polish"):
        value = number(name)
        if value is None or not 0.0 <= value < math.inf:
            out.append(f"{name} must be a finite number >= 0, got {values[name]!r}")
    for name in ("monotone", "grow_beta", "refine", "legs"):
        boolean(name)
    choice("stop", STOPS)
    choice("planner", PLANNERS)
    return out


def options() -> list[tuple[str, type, object, str, tuple | None]]:
    """(name, type, default, help, choices) of every field, in declaration order, for a CLI."""
    hints = {"int": int, "float": float, "bool": bool, "str": str}
    return [(f.name, hints[f.type] if isinstance(f.type, str) else f.type, f.default, f.metadata["help"],
             f.metadata.get("choices")) for f in fields(PlannerConfig)]


def make_rng(rng) -> tuple[np.random.Generator, int | None]:
    """A run's random generator and its integer seed (None when a Generator was handed in)."""
    if isinstance(rng, np.random.Generator):
        return rng, None
    if isinstance(rng, (bool, np.bool_)) or not isinstance(rng, (int, np.integer)) or rng < 0:
        raise ValueError(f"seed must be an integer >= 0 or a numpy Generator, got {rng!r}")
    return np.random.default_rng(int(rng)), int(rng)
