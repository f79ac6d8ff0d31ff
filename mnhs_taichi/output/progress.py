"""Progress on the terminal: an observer that shows every long stage of a run on stderr.

The seed search and the grid search get a spinner with the elapsed time, the EA a bar over its
generations with the best length so far. Nothing is shown when stderr is not a terminal.
"""

import math
import sys

STAGE_NAMES = {"seed": "seed path (coarse-grid MNHS)", "search": "grid MNHS search", "refine": "refining"}


class Progress:
    def __init__(self, total: int, enabled: bool | None = None):
        self.total = total
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        self.stage = None

    def _tqdm(self, **kwargs):
        from tqdm import tqdm

        return tqdm(file=sys.stderr, dynamic_ncols=True, leave=False, **kwargs)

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
