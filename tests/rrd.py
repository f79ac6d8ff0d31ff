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
