"""The entry points: :func:`plan` runs a planner to the end, :func:`make_planner` builds the one a
config names (the stepping EA engine of ``engine/planner.py``, the grid search of ``engine/oneshot.py`` or the
exact optimum of ``exact.py``)."""

from mnhs_taichi.config import PlannerConfig
from mnhs_taichi.events import PlanResult
from mnhs_taichi.engine.planner import Planner


def make_planner(m, start=None, goal=None, config: PlannerConfig = PlannerConfig(), seed=0, observer=None,
                 sight=None):
    """The planner ``config.planner`` names, the problem checked and nothing run yet: a
    :class:`Planner` ("ea"), a :class:`~mnhs_taichi.engine.oneshot.GridPlanner` ("mnhs") or an
    :class:`~mnhs_taichi.exact.ExactPlanner` ("exact"). All have
    ``observer`` and ``run(should_stop=None)``."""
    if config.planner == "mnhs":
        from mnhs_taichi.engine.oneshot import GridPlanner

        return GridPlanner(m, start, goal, config, seed=seed, observer=observer)
    if config.planner == "exact":
        from mnhs_taichi.exact import ExactPlanner

        return ExactPlanner(m, start, goal, config, seed=seed, observer=observer)
    return Planner(m, start, goal, config, rng=seed, sight=sight, observer=observer)


def plan(m, start=None, goal=None, config: PlannerConfig = PlannerConfig(), seed=0, observer=None,
         should_stop=None, sight=None, recorder=None) -> PlanResult:
    """Plan a path on ``m`` from cell ``start`` to cell ``goal`` ((x, y) ints; None = defaults).

    ``planner="ea"``: ``Planner(m, start, goal, config, rng=seed, sight=sight, observer=observer).run()``;
    ``planner="mnhs"``: grid MNHS alone (``engine/oneshot.py``); ``planner="exact"``: the exact optimum
    (``exact.py``). ``recorder`` is the old name of ``observer``. Raises ``EndpointError`` for a start or goal off the map or not free.
    """
    observer = observer if observer is not None else recorder
    return make_planner(m, start, goal, config, seed=seed, observer=observer, sight=sight).run(should_stop)
