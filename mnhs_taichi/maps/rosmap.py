"""ROS map_server maps: a YAML file beside an image, cells free, occupied or unknown, in metres.

The YAML (as ROS's map_server and nav2_map_server read it)::

    image: map.pgm              # relative to the YAML
    resolution: 0.05            # m per pixel
    origin: [-10.0, -10.0, 0.0] # the lower-left pixel's corner in the map frame (x, y, yaw); yaw must be 0
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary               # optional: trinary (default), scale or raw

Each pixel's shade s = v / 255 (the mean of the colour channels) gives the occupancy
p = 1 - s (p = s with ``negate: 1``); then, as nav2_map_server's ``map_io``:

- ``trinary``: occupied if p > occupied_thresh, free if p < free_thresh, else unknown;
- ``scale``: the same, except a not fully opaque pixel is unknown and a p between the thresholds is
  the occupancy value rint(100 (p - free_thresh) / (occupied_thresh - free_thresh));
- ``raw``: the occupancy value is rint(255 s) when it is in 0..100, else unknown.

Occupancy values between 0 and 100 are costs, not obstacles, to a ROS costmap (its lethal threshold
is 100): here too a cell is an obstacle at 100, unknown at -1, free otherwise.
"""

import math
from pathlib import Path

import numpy as np

from mnhs_taichi.errors import MapError, cut, shown

MODES = ("trinary", "scale", "raw")
UNKNOWN, FREE, OCCUPIED = -1, 0, 100
REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate")


def occupancy(image: np.ndarray, mode: str, negate: bool, occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """(H, W) int8 ROS occupancy values (-1 unknown, 0..100) of an image (H, W) or (H, W, C) uint8."""
    image = np.asarray(image)
    colour = image[..., :3] if image.ndim == 3 and image.shape[2] >= 3 else image.reshape(image.shape[:2] + (-1,))[..., :1]
    shade = colour.astype(np.float64).mean(axis=-1) / 255.0
    occ = shade if negate else 1.0 - shade
    if mode == "raw":
        value = np.rint(shade * 255.0)
        return np.where(value <= OCCUPIED, value, UNKNOWN).astype(np.int8)
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    out[occ > occupied_thresh] = OCCUPIED
    out[occ < free_thresh] = FREE
    if mode == "scale":
        between = (occ <= occupied_thresh) & (occ >= free_thresh)
        scaled = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        out[between] = scaled[between].astype(np.int8)
        if image.ndim == 3 and image.shape[2] in (2, 4):
            out[image[..., -1] != 255] = UNKNOWN
    return out


def _number(path: Path, meta: dict, key: str, low: float, high: float) -> float:
    value = meta[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise MapError(path, f"{key} must be a number in [{low:g}, {high:g}], got {shown(value)}")
    return float(value)


MAX_YAML_BYTES = 1 << 20   # a map_server YAML is a few lines


def _loader():
    """PyYAML's safe loader without aliases: a map_server YAML has no use for them, and nested ones
    expand without bound (a "billion laughs" file)."""
    import yaml

    class NoAliases(yaml.SafeLoader):
        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                raise yaml.YAMLError("aliases (*name) are not allowed in a map YAML")
            return super().compose_node(parent, index)

    return NoAliases


def read_yaml(path: Path) -> dict:
    """The checked map_server YAML: image (a Path), resolution, origin (x, y), negate, thresholds, mode."""
    import yaml

    if path.stat().st_size > MAX_YAML_BYTES:
        raise MapError(path, f"{path.stat().st_size} bytes: too large for a map_server YAML (at most {MAX_YAML_BYTES})")
    try:
        meta = yaml.load(path.read_text(), Loader=_loader())   # noqa: S506 (a safe loader, no aliases)
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise MapError(path, f"not a readable YAML file ({cut(str(error).splitlines()[0], 120)})") from None
    if not isinstance(meta, dict):
        raise MapError(path, "not a map_server YAML (expected keys such as image and resolution)")
    missing = [key for key in REQUIRED if key not in meta]
    if missing:
        raise MapError(path, f"missing key {missing[0]}" + (f" (and {', '.join(missing[1:])})" if missing[1:] else ""))
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise MapError(path, f"image must be a file name, got {shown(meta['image'])}")
    image = (path.parent / meta["image"]).resolve()
    if not image.is_file():
        raise MapError(path, f"image {cut(meta['image'])}: no such file next to the YAML")
    resolution = _number(path, meta, "resolution", 0.0, math.inf)
    if resolution <= 0 or not math.isfinite(resolution):
        raise MapError(path, f"resolution must be a positive number of m per pixel, got {shown(meta['resolution'])}")
    origin = meta["origin"]
    if (not isinstance(origin, list) or len(origin) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin)):
        raise MapError(path, f"origin must be [x, y, yaw] in m and rad, got {shown(origin)}")
    if origin[2] != 0:
        raise MapError(path, f"origin yaw {origin[2]:g}: only maps with yaw 0 are supported")
    occupied, free = (_number(path, meta, key, 0.0, 1.0) for key in ("occupied_thresh", "free_thresh"))
    if free >= occupied:
        raise MapError(path, f"free_thresh {free:g} must be below occupied_thresh {occupied:g}")
    if meta["negate"] not in (0, 1, True, False):
        raise MapError(path, f"negate must be 0 or 1, got {shown(meta['negate'])}")
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(path, f"mode must be one of {', '.join(MODES)}, got {shown(mode)}")
    return {"image": image, "resolution": resolution, "origin": (float(origin[0]), float(origin[1])),
            "negate": bool(meta["negate"]), "occupied_thresh": occupied, "free_thresh": free, "mode": mode}
