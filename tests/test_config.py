"""PlannerConfig (``config.py``) and SimConfig (``sim/config.py``): the paper's defaults, checked
against the paper's own numbers, and every bad value refused in one line."""

import dataclasses

import numpy as np
import pytest

from mnhs_taichi import PlannerConfig
from mnhs_taichi.config import ConfigError, options
from mnhs_taichi.sim.config import SimConfig


def test_the_defaults_are_the_paper_s():
    # Section VI of the paper: population 125, 100 generations, elite 2, crossover 0.78, mutation
    # 0.06, beta (the points per individual) 5, alpha (neurons) 2.
    config = PlannerConfig()
    assert (config.population, config.generations, config.elite, config.crossover, config.mutation,
            config.beta, config.alpha) == (125, 100, 2, 0.78, 0.06, 5, 2)
    assert config.radius == 0.0 and config.stop == "optimal" and config.planner == "ea"


def test_every_field_is_an_option_with_its_default():
    fields = {f.name: f.default for f in dataclasses.fields(PlannerConfig)}
    listed = {name: default for name, _, default, _, _ in options()}
    assert listed == fields and len(listed) == 18


def test_config_accepts_numpy_scalars_and_reports_every_problem_at_once():
    config = PlannerConfig(alpha=np.int64(3), crossover=np.float32(0.5), monotone=np.bool_(True))
    assert config.alpha == 3
    with pytest.raises(ConfigError) as caught:
        PlannerConfig(alpha=0, mutation=2.0, refine="yes", monotone=1, stop="never")
    message = str(caught.value)
    assert "\n" not in message
    for name in ("alpha", "mutation", "refine", "monotone", "stop"):
        assert name in message


@pytest.mark.parametrize("field, value", [("alpha", 0), ("beta", 0), ("population", 1), ("generations", 0),
                                          ("elite", 125), ("elite", -1), ("crossover", 1.1), ("mutation", -0.1),
                                          ("radius", -2.0), ("stop", "never"), ("planner", "rrt"),
                                          ("seed_fraction", 2.0), ("alpha", 1.5), ("polish", -1.0),
                                          ("polish", float("inf")), ("stall", -1), ("stall", 2.5)])
def test_config_out_of_range_is_refused(field, value):
    with pytest.raises(ConfigError, match=field):
        PlannerConfig(**{field: value})




@pytest.mark.parametrize("field, value", [("replan_every", 0.0), ("horizon", -1.0), ("headings", 0), ("detours", 1.5),
                                          ("safety", float("nan")), ("margin", float("inf")), ("planner", "fast")])
def test_a_bad_sim_config_is_refused_naming_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        SimConfig(**{field: value})


def test_sim_config_defaults_are_the_documented_ones():
    config = SimConfig()
    assert (config.replan_every, config.horizon, config.lookahead, config.headings, config.detours) == (0.25, 1.0, 1.0, 16, 4)
    assert config.planner.legs is False and config.planner.population == 25 and config.planner.alpha == 1
