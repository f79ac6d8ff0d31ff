"""Progress on the terminal: an observer that shows every long stage of a run on stderr.

The seed search and the grid search get a spinner with the elapsed time, the EA a bar over its
generations with the best length so far. Nothing is shown when stderr is not a terminal.
"""

import math
import sys

STAGE_NAMES = {"seed": "seed path (coarse-grid MNHS)", "search": "grid MNHS search", "refine": "refining"}


class Progress:
    """The planner's stages; the generations' bar counts the generations that may run (the
    leg-wise EA runs a fifth of the configured ones), as the run announces them; a run whose best
    path stalls (``PlannerConfig.stall``) ends sooner, and says so in its notes."""

    def __init__(self, total: int, enabled: bool | None = None):
        self.total = total
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        self.stage = None

    def _tqdm(self, **kwargs):
        from tqdm import tqdm

        return tqdm(file=sys.stderr, dynamic_ncols=True, leave=False, **kwargs)

    def on_start(self, start) -> None:
        if start.generations:
            self.total = start.generations

    def on_stage(self, stage: str, running: bool) -> None:
        if not self.enabled:
            return
        if running:
            self.stage = self._tqdm(desc=STAGE_NAMES.get(stage, stage), bar_format="{desc}: {elapsed}")
        elif self.stage is not None:
            self.stage.close()
            self.stage = None

    def on_generation(self, snap) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            self.bar = self._tqdm(total=self.total, unit="gen", desc="planning")
        best = snap.record.best
        self.bar.set_postfix_str(f"best {best:.1f} px, feasible {snap.record.feasible_share:.0%}"
                                 if math.isfinite(best) else "no feasible path yet")
        self.bar.update(1)

    def close(self) -> None:
        for bar in (self.stage, self.bar):
            if bar is not None:
                bar.close()
        self.stage = self.bar = None


class SimProgress:
    """A scenario run: a bar over simulated time, up to the scenario's time limit (s)."""

    def __init__(self, enabled: bool | None = None):
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None

    def on_sim_start(self, start) -> None:
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(file=sys.stderr, dynamic_ncols=True, leave=False, total=start.scenario.time_limit,
                            unit="s", desc=f"{start.scenario.name}: simulated",
                            bar_format="{desc} {n:.1f} of {total:g} s |{bar}| {elapsed}")

    def on_tick(self, tick) -> None:
        if self.bar is not None:
            self.bar.update(tick.t - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
