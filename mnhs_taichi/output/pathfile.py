"""The path to take away (SPEC, "Robot maps and path files"), written by its file's suffix:

- ``.json``: status, seed, ``length_px``, ``path_px`` and, where the map has a scale, ``length_m``,
  ``path_m`` (metres in the map frame);
- ``.csv``: one point a row, header ``x_px,y_px,x_m,y_m`` (the metre columns empty without a scale);
- ``.yaml``: a ROS ``nav_msgs/Path`` as ``ros2 topic echo`` prints it, in the ``map`` frame (needs a
  scale): each pose faces along the path (a quaternion of the segment's heading), headers stamped 0.

Coordinates are rounded to ``DECIMALS`` (6) places, px and m.

Written to a temporary file beside the target and moved into place, so a reader never sees half.
"""

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from mnhs_taichi.output import files
from mnhs_taichi.output.files import write_atomic

SUFFIXES = (".json", ".csv", ".yaml", ".yml")


class PathFileError(ValueError):
    """A path file that cannot be written as asked; the message is one line."""


def check_target(path: Path, has_scale: bool) -> None:
    """Refuse, before planning, a target this module could not write."""
    if path.suffix.lower() not in SUFFIXES:
        raise PathFileError(f"--path-out {path}: the suffix must be one of {', '.join(SUFFIXES)}")
    if path.suffix.lower() in (".yaml", ".yml") and not has_scale:
        raise PathFileError(f"--path-out {path}: a nav_msgs/Path YAML is in metres and needs a map with a scale "
                            "(a ROS .yaml map)")
    try:
        files.check_target("--path-out", path, SUFFIXES, "a path file")
    except files.OutputError as error:
        raise PathFileError(str(error)) from None


DECIMALS = 6   # px and m are written to 1e-6 (a micrometre on a 5 cm map), without float noise


def _metres(result, grid_map) -> np.ndarray | None:
    if not grid_map.has_scale:
        return None
    return np.round(result.to_world(grid_map.resolution, grid_map.origin, grid_map.height), DECIMALS)


def _px(result) -> np.ndarray:
    return np.round(np.asarray(result.path, dtype=np.float64), DECIMALS)


def _rounded(value: float) -> float | None:
    return round(float(value), DECIMALS) if math.isfinite(value) else None


def headings(points: np.ndarray) -> np.ndarray:
    """(K,) rad: each pose faces along the segment that leaves it (the last, along the one that
    arrives); 0 for a path of one point."""
    if len(points) < 2:
        return np.zeros(len(points))
    step = np.diff(points, axis=0)
    yaw = np.arctan2(step[:, 1], step[:, 0])
    return np.append(yaw, yaw[-1])


def as_json(result, grid_map) -> str:
    record = {"status": result.status.value, "seed": result.seed, "length_px": _rounded(result.length),
              "path_px": _px(result).tolist()}
    metres = _metres(result, grid_map)
    if metres is not None:
        record["length_m"] = _rounded(result.length * grid_map.resolution)
        record["path_m"] = metres.tolist()
    return json.dumps(record) + "\n"


def as_csv(result, grid_map) -> str:
    metres = _metres(result, grid_map)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["x_px", "y_px", "x_m", "y_m"])
    for k, (x, y) in enumerate(_px(result)):
        writer.writerow([repr(float(x)), repr(float(y))] +
                        (["", ""] if metres is None else [repr(float(metres[k, 0])), repr(float(metres[k, 1]))]))
    return out.getvalue()


def as_nav_path(result, grid_map) -> str:
    import yaml

    metres = _metres(result, grid_map)
    def header():   # stamp 0: no time, ROS's "latest"; a dict each, so the YAML has no aliases
        return {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "map"}

    poses = [{"header": header(),
              "pose": {"position": {"x": float(x), "y": float(y), "z": 0.0},
                       "orientation": {"x": 0.0, "y": 0.0, "z": round(math.sin(yaw / 2), DECIMALS),
                                       "w": round(math.cos(yaw / 2), DECIMALS)}}}
             for (x, y), yaw in zip(metres, headings(metres))]
    return yaml.safe_dump({"header": header(), "poses": poses}, sort_keys=False)


def write(path: str | Path, result, grid_map) -> Path:
    """Write ``result``'s path to ``path`` in the format its suffix names; returns the path."""
    path = Path(path)
    check_target(path, grid_map.has_scale)
    suffix = path.suffix.lower()
    text = {".json": as_json, ".csv": as_csv}.get(suffix, as_nav_path)(result, grid_map)
    return write_atomic(path, text)
