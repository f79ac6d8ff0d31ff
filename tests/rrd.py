"""Read a .rrd back with the SDK (rerun 0.41: rerun.chunk.RrdReader) into a plain summary."""

from collections import defaultdict
from pathlib import Path


def read_recording(path: Path) -> dict:
    """{entity: {"static": bool, "timelines": {name: sorted values}, "columns": set, "rows": int}},
    plus "__blueprints__": the number of blueprints stored."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    summary: dict = defaultdict(lambda: {"static": False, "timelines": defaultdict(list), "columns": set(), "rows": 0})
    for chunk in reader.store().stream().to_chunks():
        entity = chunk.entity_path
        batch = chunk.to_record_batch()
        info = summary[entity]
        info["static"] |= chunk.is_static
        info["rows"] += chunk.num_rows
        info["columns"] |= set(batch.schema.names)
        for timeline in chunk.timeline_names:
            if timeline == "log_time":
                continue
            column = batch.column(timeline)
            values = column.cast("int64").to_pylist() if str(column.type).startswith("duration") else column.to_pylist()
            info["timelines"][timeline].extend(values)
    for info in summary.values():
        info["timelines"] = {k: sorted(v) for k, v in info["timelines"].items()}
    result = dict(summary)
    result["__blueprints__"] = len(reader.blueprints())
    return result


def scalars(path: Path, entity: str) -> list[float]:
    from rerun.chunk import RrdReader

    values = []
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            order = batch.column("generation").to_pylist()
            column = [v[0] for v in batch.column("Scalars:scalars").to_pylist()]
            values.extend(v for _, v in sorted(zip(order, column)))
    return values


def blueprint_views(path: Path) -> set[tuple[str, str]]:
    """(view class, origin) of every view of the recording's blueprint, e.g. ("2D", "map")."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    views = set()
    for blueprint in reader.blueprints():
        for chunk in reader.store(store=blueprint).stream().to_chunks():
            batch = chunk.to_record_batch()
            if "ViewBlueprint:class_identifier" in batch.schema.names:
                kinds = batch.column("ViewBlueprint:class_identifier").to_pylist()
                origins = batch.column("ViewBlueprint:space_origin").to_pylist()
                views |= {(k[0], o[0]) for k, o in zip(kinds, origins)}
    return views


def recording_ids(path: Path) -> list[str]:
    from rerun.chunk import RrdReader

    return [str(entry.recording_id) for entry in RrdReader(str(path)).recordings()]


def component(path: Path, entity: str, column: str) -> list:
    """Every row's value of ``column`` (e.g. "Points2D:positions") logged to ``entity``, in file order."""
    from rerun.chunk import RrdReader

    values = []
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                values.extend(batch.column(column).to_pylist())
    return values
