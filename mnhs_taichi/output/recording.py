"""The Rerun recording: an observer of the planners that writes every generation to a ``.rrd`` file.

Layout (SPEC, "Recording layout"), timeline ``generation``: ``map`` (occupancy image, static),
``map/start``, ``map/goal``, ``config`` (static); per generation ``map/population``,
``map/best/waypoints``, ``map/best/edges``, ``map/best/path``, ``fitness/best``, ``fitness/mean``,
``stats/feasible_share``; at the end ``map/final/path``, the reported path, and ``map/robot``
driving it on timeline ``sim_time`` (seconds). With the grid planner (``planner="mnhs"``) the
search is recorded on timeline ``search_step``: ``map/search/neuron_<k>`` holds the cells neuron k
expanded, and the map view accumulates them, as the paper's figure 1(b) numbers them.

The recorder only listens: the blueprint is chosen from the problem it is told about, and every
run gets a recording id of its own. The file is written to a temporary file of this process in the
target's folder and moved into place by :meth:`RerunRecorder.close` (an atomic replace), so an
earlier good recording is never replaced by a broken one and concurrent runs on one target leave one
complete recording: the last to finish.
"""

import json
import math
import os
import uuid
from dataclasses import asdict
from pathlib import Path

import numpy as np

from mnhs_taichi.geometry.polyline import arc_lengths, points_at
from mnhs_taichi.output.files import temporary_beside
from mnhs_taichi.output.style import COLOURS, map_image

NEURON_COLOURS = [(235, 60, 60), (60, 120, 235), (40, 180, 90), (230, 160, 20), (160, 70, 210), (20, 180, 190)]
SIM_FPS = 30.0
MAX_SIM_FRAMES = 3000


class RecordingError(OSError):
    """The recording cannot be written where it was asked for; the message is one line."""


def blueprint(planner: str = "ea"):
    """The map view beside the plots of what this planner produces, and the config below them."""
    import rerun.blueprint as rrb

    config = rrb.TextDocumentView(origin="config", name="config")
    if planner == "exact":   # one answer, no generations: the map and the config
        return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="map", name="map"), config,
                                            column_shares=[3, 1]), collapse_panels=True)
    if planner == "mnhs":
        whole_search = rrb.VisibleTimeRange("search_step", start=rrb.TimeRangeBoundary.infinite(),
                                            end=rrb.TimeRangeBoundary.cursor_relative())
        map_view = rrb.Spatial2DView(origin="map", name="map", time_ranges=whole_search)
        return rrb.Blueprint(rrb.Horizontal(map_view, config, column_shares=[3, 1]), collapse_panels=True)
    side = rrb.Vertical(
        rrb.TimeSeriesView(origin="fitness", name="path length (px)"),
        rrb.TimeSeriesView(origin="stats", name="feasible share"),
        config,
        row_shares=[3, 2, 2],
    )
    map_view = rrb.Spatial2DView(origin="map", name="map")
    return rrb.Blueprint(rrb.Horizontal(map_view, side, column_shares=[3, 2]), collapse_panels=True)


class RerunRecorder:
    """Planner observer writing the recording to ``path``; call :meth:`close` (or :meth:`abort`).

    ``speed``: the robot's replay speed, px/s; ``context``: more entries for the ``config`` text (the
    backend, say). Raises :class:`RecordingError` when the target's folder cannot be written.
    """

    def __init__(self, path: str | Path, *, speed: float = 200.0, context: dict | None = None):
        import rerun as rr

        self.rr = rr
        self.path = Path(path)
        try:
            handle, tmp = temporary_beside(self.path)
        except OSError as error:
            raise RecordingError(f"{self.path}: cannot write in {self.path.parent}: {error.strerror}") from None
        self.tmp = Path(tmp)
        self.speed = float(speed)
        self.context = dict(context or {})
        self.config: dict = {}   # the config document, logged at the start and again after an early stop
        try:
            os.close(handle)
            self.rec = rr.RecordingStream("mnhs_taichi", recording_id=uuid.uuid4())
            self.rec.save(str(self.tmp))
        except BaseException:   # a Ctrl-C here included: no temporary file is left behind
            self.tmp.unlink(missing_ok=True)
            raise
        self.radius = 0.0
        self.scale = 1.0

    def on_start(self, start) -> None:
        rr, rec = self.rr, self.rec
        problem, grid_map = start.problem, start.problem.map
        rec.send_blueprint(blueprint(start.config.planner), make_active=True, make_default=True)
        self.radius = float(problem.radius)
        # Markers are sized for the paper's 1000 px maps and scale with the map, so they stay legible.
        self.scale = float(np.clip(max(problem.shape) / 1000.0, 0.25, 8.0))
        rec.log("map", rr.Image(map_image(problem.free, problem.grown, grid_map.unknown)), static=True)
        rec.log("map/start", rr.Points2D([problem.source], radii=[8.0 * self.scale], colors=[COLOURS["start"]],
                                         labels=["start"]), static=True)
        rec.log("map/goal", rr.Points2D([problem.target], radii=[8.0 * self.scale], colors=[COLOURS["goal"]],
                                        labels=["goal"]), static=True)
        config = {"map": grid_map.name, "seed": start.seed, "start": list(problem.start),
                  "goal": list(problem.goal), "effective_beta": start.beta, **asdict(start.config),
                  "speed": self.speed, **self.context}
        if start.generations:   # what ran, beside what was asked for
            config["effective"] = {"beta": start.beta, "generations": start.generations,
                                   "population": start.individuals,
                                   "leg_wise": start.individuals != start.config.population}
        if grid_map.resolution is not None:
            config.update(resolution=grid_map.resolution, origin=list(grid_map.origin))
        self.config = config
        self._log_config()

    def _log_config(self) -> None:
        text = "```json\n" + json.dumps(self.config, indent=2) + "\n```"
        self.rec.log("config", self.rr.TextDocument(text, media_type=self.rr.MediaType.MARKDOWN), static=True)

    def on_generation(self, snap) -> None:
        rr, rec = self.rr, self.rec
        rec.set_time("generation", sequence=snap.generation)
        rec.log("map/population", rr.Points2D(snap.waypoints.reshape(-1, 2), radii=2.5 * self.scale,
                                              colors=[COLOURS["population"]]))
        rec.log("map/best/waypoints", rr.Points2D(snap.best_waypoints, radii=6.0 * self.scale, colors=[COLOURS["waypoints"]]))
        rec.log("map/best/edges", rr.LineStrips2D(list(snap.best_edges), radii=1.0 * self.scale, colors=[COLOURS["edges"]]))
        rec.log("map/best/path", rr.LineStrips2D([snap.best_path] if len(snap.best_path) else [],
                                                 radii=3.0 * self.scale, colors=[COLOURS["path"]]))
        record = snap.record
        for entity, value in (("fitness/best", record.best), ("fitness/mean", record.mean),
                              ("stats/feasible_share", record.feasible_share)):
            if math.isfinite(value):
                rec.log(entity, rr.Scalars([value]))

    def on_search_step(self, frame) -> None:
        rr, rec = self.rr, self.rec
        rec.set_time("search_step", sequence=frame.step)
        for neuron, cells in enumerate(frame.cells):
            if len(cells):
                colour = NEURON_COLOURS[neuron % len(NEURON_COLOURS)]
                rec.log(f"map/search/neuron_{neuron + 1}", rr.Points2D(cells + 0.5, radii=0.5, colors=[colour]))

    def on_finish(self, result) -> None:
        effective = self.config.get("effective")
        if effective is not None and result.history and len(result.history) != effective["generations"]:
            effective["generations"] = len(result.history)   # an early stop: what ran, not what was planned
            self._log_config()
        if not result.feasible:
            return
        final = self.rr.LineStrips2D([result.path], radii=3.5 * self.scale, colors=[COLOURS["final"]])
        if result.history:
            # It appears with the last generation, the EA's own paths stay as they were.
            self.rec.set_time("generation", sequence=result.history[-1].generation)
            self.rec.log("map/final/path", final)
        else:
            self.rec.log("map/final/path", final, static=True)
        self._drive(result.path)

    def _drive(self, path: np.ndarray) -> None:
        """The robot, a disc of the robot radius, drives ``path`` at ``speed`` px/s on ``sim_time``
        only (one column, stamped with no other timeline)."""
        rr = self.rr
        along = arc_lengths(path)
        duration = along[-1] / self.speed
        frames = int(min(MAX_SIM_FRAMES, max(2, math.ceil(duration * SIM_FPS) + 1)))
        times = np.linspace(0.0, duration, frames)
        distance = times * self.speed
        xy = points_at(path, distance, along)
        radius = max(self.radius, 4.0 * self.scale)
        self.rec.send_columns(
            "map/robot", indexes=[rr.TimeColumn("sim_time", duration=times)],
            columns=rr.Points2D.columns(positions=xy, radii=np.full(frames, radius),
                                        colors=np.tile(COLOURS["robot"], (frames, 1))))

    def close(self) -> Path:
        """Finish the file and move it into place (atomically replacing an older one)."""
        try:
            self.rec.flush()
            self.rec.disconnect()
            os.replace(self.tmp, self.path)
        except BaseException:   # a second Ctrl-C while the file is finished: drop it, keep the old one
            self.tmp.unlink(missing_ok=True)
            raise
        return self.path

    def abort(self) -> None:
        """Drop the half-written file; whatever was at ``path`` before stays."""
        try:
            self.rec.disconnect()
        finally:
            self.tmp.unlink(missing_ok=True)


def sim_blueprint():
    """The world beside the clearance and re-plan latency plots, the events below them."""
    import rerun.blueprint as rrb

    side = rrb.Vertical(
        rrb.TimeSeriesView(origin="sim/clearance", name="clearance (px)"),
        rrb.TimeSeriesView(origin="sim/replan_ms", name="re-plan latency (ms)"),
        rrb.TextLogView(origin="events", name="events"),
        row_shares=[2, 2, 3],
    )
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="world", name="world"), side,
                                        column_shares=[3, 2]), collapse_panels=True)


class SimRecorder(RerunRecorder):
    """Observer of a :class:`~mnhs_taichi.sim.simulation.Simulation` on timeline ``sim_time`` (SPEC, "Dynamic
    scenarios"): ``world/map`` (static), ``world/obstacles`` (each tick), ``world/robot``,
    ``world/plan``, ``world/trail``, ``events`` (re-plans, waits, steps aside), ``sim/clearance``
    (px from the robot disc to the nearest obstacle or wall) and ``sim/replan_ms``. ``close`` and
    ``abort`` as for :class:`RerunRecorder`."""

    TRAIL_EVERY = 5   # ticks between two trail updates

    def on_sim_start(self, start) -> None:
        rr, rec = self.rr, self.rec
        scenario, problem = start.scenario, start.problem
        rec.send_blueprint(sim_blueprint(), make_active=True, make_default=True)
        self.radius = float(scenario.robot.radius)
        self.trail: list = []
        self.scale = float(np.clip(max(problem.shape) / 1000.0, 0.25, 8.0))
        rec.log("world/map", rr.Image(map_image(problem.free, problem.grown, problem.map.unknown)), static=True)
        for name, cell in (("start", scenario.start), ("goal", scenario.goal)):
            rec.log(f"world/{name}", rr.Points2D([np.add(cell, 0.5)], radii=[6.0 * self.scale],
                                                 colors=[COLOURS[name]], labels=[name]), static=True)
        config = {"scenario": scenario.name, "map": scenario.map, "seed": scenario.seed, "dt": scenario.dt,
                  "time_limit": scenario.time_limit, "robot": asdict(scenario.robot),
                  "obstacles": len(scenario.obstacles), **self.context}
        rec.log("config", rr.TextDocument("```json\n" + json.dumps(config, indent=2) + "\n```",
                                          media_type=rr.MediaType.MARKDOWN), static=True)

    def on_tick(self, tick) -> None:
        rr, rec = self.rr, self.rec
        sensed, position, plan = tick.sensed, tick.position, tick.plan
        rec.set_time("sim_time", duration=float(tick.t))
        discs = np.all(sensed.half == 0, axis=1)
        rec.log("world/obstacles/discs", rr.Points2D(sensed.centre[discs], radii=sensed.rho[discs],
                                                     colors=[COLOURS["obstacle"]]))
        rec.log("world/obstacles/boxes", rr.Boxes2D(centers=sensed.centre[~discs], half_sizes=sensed.half[~discs],
                                                    colors=[COLOURS["obstacle"]]))
        rec.log("world/robot", rr.Points2D([position], radii=[max(self.radius, 3.0 * self.scale)],
                                           colors=[COLOURS["robot"]]))
        rec.log("world/plan", rr.LineStrips2D([plan] if plan is not None and len(plan) > 1 else [],
                                              radii=1.5 * self.scale, colors=[COLOURS["path"]]))
        self.trail.append(np.asarray(position, dtype=np.float64))
        if len(self.trail) % self.TRAIL_EVERY == 1:
            rec.log("world/trail", rr.LineStrips2D([np.asarray(self.trail)], radii=1.0 * self.scale,
                                                   colors=[COLOURS["trail"]]))
        rec.log("sim/clearance", rr.Scalars([tick.clearance]))

    def on_event(self, t, text) -> None:
        self.rec.set_time("sim_time", duration=float(t))
        self.rec.log("events", self.rr.TextLog(text))

    def on_replan(self, t, milliseconds) -> None:
        self.rec.set_time("sim_time", duration=float(t))
        self.rec.log("sim/replan_ms", self.rr.Scalars([float(milliseconds)]))
