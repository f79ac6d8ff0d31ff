"""The Rerun recording: an observer of the planner that writes every generation to a ``.rrd`` file.

Layout (SPEC, "Recording layout"), timeline ``generation``: ``map`` (occupancy image, static),
``map/start``, ``map/goal``, ``config`` (static); per generation ``map/population``,
``map/best/waypoints``, ``map/best/edges``, ``map/best/path``, ``fitness/best``, ``fitness/mean``,
``stats/feasible_share``; after planning, ``map/robot`` drives the final path on timeline
``sim_time`` (seconds). With the grid planner (``planner="mnhs"``) the search itself is recorded on
timeline ``search_step``: ``map/search/neuron_<k>`` holds the cells neuron k expanded, and the map
view accumulates them, as the paper's figure 1(b) numbers them.

The file is written through an explicit ``rr.RecordingStream`` to ``<path>.tmp`` and moved into place
only by :meth:`RerunRecorder.close`, so an earlier good recording is never replaced by a broken one.
"""

import json
import math
import os
import uuid
from dataclasses import asdict
from pathlib import Path

import numpy as np

OBSTACLE, INFLATED, FREE = 35, 120, 238
COLOURS = {
    "population": (90, 140, 255, 110),
    "waypoints": (255, 190, 0, 255),
    "edges": (60, 190, 110, 150),
    "path": (235, 40, 60, 255),
    "start": (40, 200, 70, 255),
    "goal": (220, 40, 220, 255),
    "robot": (255, 140, 0, 255),
}
NEURON_COLOURS = [(235, 60, 60), (60, 120, 235), (40, 180, 90), (230, 160, 20), (160, 70, 210), (20, 180, 190)]
SIM_FPS = 30.0
MAX_SIM_FRAMES = 3000
MAX_SEARCH_FRAMES = 400


def map_image(base_free: np.ndarray, free: np.ndarray) -> np.ndarray:
    """(H, W) uint8: obstacles dark, the robot-radius margin mid grey, free space light."""
    image = np.full(base_free.shape, FREE, dtype=np.uint8)
    image[~free] = INFLATED
    image[~base_free] = OBSTACLE
    return image


def blueprint(search: bool = False):
    """The map view beside the fitness plot (and stats and config below it)."""
    import rerun.blueprint as rrb

    map_view = rrb.Spatial2DView(origin="map", name="map")
    if search:
        map_view = rrb.Spatial2DView(
            origin="map", name="map",
            time_ranges=rrb.VisibleTimeRange("search_step", start=rrb.TimeRangeBoundary.infinite(),
                                             end=rrb.TimeRangeBoundary.cursor_relative()))
    side = rrb.Vertical(
        rrb.TimeSeriesView(origin="fitness", name="path length (px)"),
        rrb.TimeSeriesView(origin="stats", name="feasible share"),
        rrb.TextDocumentView(origin="config", name="config"),
        row_shares=[3, 2, 2],
    )
    return rrb.Blueprint(rrb.Horizontal(map_view, side, column_shares=[3, 2]), collapse_panels=True)


class RerunRecorder:
    """Planner observer writing the recording to ``path``; call :meth:`close` (or :meth:`abort`)."""

    def __init__(self, path: str | Path, *, speed: float = 200.0, search: bool = False, run_id: str = ""):
        import rerun as rr

        self.rr = rr
        self.path = Path(path)
        self.tmp = self.path.with_name(self.path.name + ".tmp")
        self.speed = float(speed)
        recording_id = uuid.uuid5(uuid.NAMESPACE_URL, f"mnhs-taichi/{run_id or self.path.name}")
        self.rec = rr.RecordingStream("mnhs_taichi", recording_id=recording_id)
        self.rec.save(str(self.tmp), default_blueprint=blueprint(search))
        self.radius = 0.0
        self.generations = 0

    def on_start(self, problem) -> None:
        rr, rec = self.rr, self.rec
        self.radius = float(problem.config.radius)
        rec.log("map", rr.Image(map_image(problem.base_free, problem.free)), static=True)
        rec.log("map/start", rr.Points2D([problem.source], radii=[8.0], colors=[COLOURS["start"]],
                                         labels=["start"]), static=True)
        rec.log("map/goal", rr.Points2D([problem.target], radii=[8.0], colors=[COLOURS["goal"]],
                                        labels=["goal"]), static=True)
        config = {"map": problem.name, "seed": problem.seed, "start": list(problem.start),
                  "goal": list(problem.goal), "effective_beta": problem.beta, **asdict(problem.config)}
        text = "```json\n" + json.dumps(config, indent=2) + "\n```"
        rec.log("config", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def on_generation(self, snap) -> None:
        rr, rec = self.rr, self.rec
        rec.set_time("generation", sequence=snap.generation)
        rec.log("map/population", rr.Points2D(snap.waypoints.reshape(-1, 2), radii=2.5,
                                              colors=[COLOURS["population"]]))
        rec.log("map/best/waypoints", rr.Points2D(snap.best_waypoints, radii=6.0, colors=[COLOURS["waypoints"]]))
        rec.log("map/best/edges", rr.LineStrips2D(list(snap.best_edges), radii=1.0, colors=[COLOURS["edges"]]))
        rec.log("map/best/path", rr.LineStrips2D([snap.best_path] if len(snap.best_path) else [],
                                                 radii=3.0, colors=[COLOURS["path"]]))
        record = snap.record
        for entity, value in (("fitness/best", record.best), ("fitness/mean", record.mean),
                              ("stats/feasible_share", record.feasible_share)):
            if math.isfinite(value):
                rec.log(entity, rr.Scalars([value]))
        self.generations += 1

    def on_finish(self, result) -> None:
        if result.search is not None and result.search.trace is not None:
            self._log_search(result.search.trace)
        if result.feasible:
            if result.history:
                # The final, refined path as the last generation's view shows it.
                self.rec.set_time("generation", sequence=result.history[-1].generation)
                self.rec.log("map/best/path", self.rr.LineStrips2D([result.path], radii=3.0,
                                                                   colors=[COLOURS["path"]]))
            else:
                self.rec.log("map/best/path", self.rr.LineStrips2D([result.path], radii=3.0,
                                                                   colors=[COLOURS["path"]]), static=True)
            self._drive(result.path)

    def _drive(self, path: np.ndarray) -> None:
        """The robot, a disc of the robot radius, drives ``path`` at ``speed`` px/s on ``sim_time``."""
        rr, rec = self.rr, self.rec
        steps = np.hypot(*np.diff(path, axis=0).T)
        along = np.concatenate([[0.0], np.cumsum(steps)])
        duration = along[-1] / self.speed
        frames = int(min(MAX_SIM_FRAMES, max(2, math.ceil(duration * SIM_FPS) + 1)))
        times = np.linspace(0.0, duration, frames)
        distance = times * self.speed
        xy = np.stack([np.interp(distance, along, path[:, 0]), np.interp(distance, along, path[:, 1])], axis=1)
        radius = max(self.radius, 4.0)
        for t, p in zip(times, xy):
            rec.set_time("sim_time", duration=float(t))
            rec.log("map/robot", rr.Points2D([p], radii=[radius], colors=[COLOURS["robot"]]))

    def _log_search(self, trace: np.ndarray) -> None:
        """Grid MNHS expansions (step, neuron, x, y) in at most MAX_SEARCH_FRAMES batches."""
        rr, rec = self.rr, self.rec
        if len(trace) == 0:
            return
        steps = trace[:, 0]
        edges = np.unique(np.linspace(0, steps.max() + 1, min(MAX_SEARCH_FRAMES, steps.max() + 1) + 1).astype(int))
        batch = np.searchsorted(edges, steps, side="right") - 1
        for frame in range(len(edges) - 1):
            rows = trace[batch == frame]
            rec.set_time("search_step", sequence=int(edges[frame]))
            for neuron in np.unique(rows[:, 1]):
                cells = rows[rows[:, 1] == neuron][:, 2:] + 0.5
                colour = NEURON_COLOURS[int(neuron) % len(NEURON_COLOURS)]
                rec.log(f"map/search/neuron_{int(neuron) + 1}", rr.Points2D(cells, radii=0.5, colors=[colour]))

    def close(self) -> Path:
        """Finish the file and move it into place (atomically replacing an older one)."""
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the half-written file; whatever was at ``path`` before stays."""
        try:
            self.rec.disconnect()
        finally:
            self.tmp.unlink(missing_ok=True)
