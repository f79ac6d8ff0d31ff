"""Moving obstacles (SPEC, "Dynamic scenarios"): the scenario format (``scenario``), the exact
continuous collision check (``collision``), the world the robot senses (``world``), the controller
(``controller``), the planning grids (``occupancy``), the re-planners (``replanners``) and the
steppable run (``simulation``: :class:`Simulation`, :func:`simulate`; ``config``: :class:`SimConfig`;
``result``: :class:`SimResult`)."""

from mnhs_taichi.sim.config import SimConfig  # noqa: F401
from mnhs_taichi.sim.result import SimResult  # noqa: F401
from mnhs_taichi.sim.scenario import Scenario, load_scenario  # noqa: F401
from mnhs_taichi.sim.simulation import Simulation, SimStart, Tick, simulate, static_optimum  # noqa: F401
