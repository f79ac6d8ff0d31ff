"""A finished run and its metrics file (SPEC, "Dynamic scenarios")."""

import dataclasses
import json
import math

import numpy as np

from mnhs_taichi.sim.scenario import Scenario


@dataclasses.dataclass
class SimResult:
    """A finished run: ``trajectory`` (T, 3) rows (t, x, y); ``plans``: (t, path) for each plan
    taken; ``replan_ms``: the latency of each re-plan; ``events``: (t, text); ``contacts``: the exact
    check's findings; ``lower_bound_time``: the static optimum / top speed (s), None when the caller
    gave no lower bound."""

    scenario: Scenario
    replanner: str
    seed: int
    reached: bool
    trajectory: np.ndarray
    plans: list
    replan_ms: list
    replans_found: int
    first_plan_ms: float
    events: list
    contacts: list
    lower_bound_time: float | None
    checked_until: float | None = None   # the collision check stopped early (Ctrl-C) at this time, s
    wall_seconds: float | None = None    # the ticks' wall time, for the real-time factor

    def metrics(self) -> dict:
        """The metrics file's content (SPEC), with ``replanner`` and ``first_plan_ms`` beside."""
        steps = np.diff(self.trajectory[:, 1:], axis=0)
        latency = np.asarray(self.replan_ms, dtype=np.float64)

        def rounded(value):
            return None if value is None or not math.isfinite(value) else round(float(value), 4)

        def stat(f):
            return rounded(f(latency)) if len(latency) else None

        return {
            "scenario": self.scenario.name, "seed": self.seed, "reached": self.reached,
            "collisions": len(self.contacts),
            "time_to_goal": rounded(self.trajectory[-1, 0]) if self.reached else None,
            "distance": rounded(float(np.hypot(*steps.T).sum()) if len(steps) else 0.0),
            "lower_bound_time": rounded(self.lower_bound_time), "replans": len(self.replan_ms),
            "replan_ms": {"median": stat(np.median), "p95": stat(lambda v: np.percentile(v, 95)), "max": stat(np.max)},
            "replanner": self.replanner, "replans_found": self.replans_found,
            "first_plan_ms": rounded(self.first_plan_ms),
            "real_time_factor": rounded(self.trajectory[-1, 0] / self.wall_seconds) if self.wall_seconds else None,
            "collision_check": "complete" if self.checked_until is None else f"stopped at {self.checked_until:g} s",
            "trajectory": [[round(float(t), 4), round(float(x), 4), round(float(y), 4)] for t, x, y in self.trajectory],
        }

    def to_json(self) -> str:
        """The metrics file's text."""
        return json.dumps(self.metrics())
