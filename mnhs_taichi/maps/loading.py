"""Map loading: image files, Moving AI ``.map`` and ROS map_server ``.yaml`` files to one occupancy grid.

The grid is ``free[row, col]``, True = traversable (the paper's 1), False = obstacle (the paper's 0).
Image pixels darker than ``threshold`` (default 128 of 255) are obstacles. This is the only module
of the package that reads files.

Moving AI ``.map`` files are parsed by ``movingai.py``, ROS maps' YAML by ``rosmap.py``.
"""

from dataclasses import dataclass
import importlib.util
from pathlib import Path

import numpy as np

from mnhs_taichi.errors import MapError, cut
from mnhs_taichi.maps.movingai import parse_map
from mnhs_taichi.stdio import silenced_stderr

UNKNOWN_POLICIES = ("blocked", "free")


def _shipped_maps() -> Path:
    """The folder of the example maps: installed as the package data ``mnhs_taichi.examples`` (a wheel
    or an editable install, see pyproject.toml), else the clone's ``maps/`` beside the package."""
    spec = importlib.util.find_spec("mnhs_taichi.examples")
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    return Path(__file__).resolve().parents[2] / "maps"


MAPS = _shipped_maps()   # the project's example maps
MAX_CELLS = 50_000_000   # about 7000 x 7000: the grids of one run then fit in a few GB
FREE_LEVEL = 206   # gray >= 206 is free: map_server's default free_thresh 0.196 (ROS's unknown grey is 205)


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid: ``free`` bool (H, W), True = the planner may cross it; ``name``: the file stem.

    ``unknown`` (H, W) bool marks cells nobody has seen (None: there are none); whether they are in
    ``free`` is the loader's ``unknown`` policy. ``resolution`` (m per px) and ``origin`` (x, y) m,
    the image's lower-left corner in the map frame, are set where the map has a scale (ROS maps).
    """

    free: np.ndarray
    name: str = "map"
    unknown: np.ndarray | None = None
    resolution: float | None = None
    origin: tuple[float, float] | None = None

    def __post_init__(self):
        for key in ("free", "unknown"):
            value = getattr(self, key)
            if value is not None:
                # A copy unless it is already a read-only bool grid: the caller's array stays theirs.
                value = np.asarray(value)
                if value.dtype != np.bool_ or value.flags.writeable or not value.flags.c_contiguous:
                    value = np.array(value, dtype=bool, order="C")
                value.setflags(write=False)
                object.__setattr__(self, key, value)

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    @property
    def height(self) -> int:
        return self.free.shape[0]

    @property
    def width(self) -> int:
        return self.free.shape[1]

    @property
    def has_scale(self) -> bool:
        return self.resolution is not None

    def to_world(self, points) -> np.ndarray:
        """Points (K, 2) px (x right, y down, from the image's top-left) -> metres in the map frame
        (x right, y up): x = ox + x_px r, y = oy + (H - y_px) r."""
        from mnhs_taichi.maps.frames import px_to_world

        return px_to_world(points, self._scale("to_world"), self.origin, self.height)

    def to_pixels(self, points) -> np.ndarray:
        """Metres in the map frame (K, 2) -> px, the inverse of :meth:`to_world`."""
        from mnhs_taichi.maps.frames import world_to_px

        return world_to_px(points, self._scale("to_pixels"), self.origin, self.height)

    def world_cell(self, point, what: str) -> tuple[int, int]:
        """The cell (col, row) that holds the point (x, y) m of the map frame; a ValueError naming
        ``what`` and the map's extent in metres when it is off the map."""
        from mnhs_taichi.maps.frames import cell_at

        x, y = self.to_pixels([point])[0]
        if not (0 <= x < self.width and 0 <= y < self.height):
            (x0, y0), (x1, y1) = self.to_world([[0, self.height], [self.width, 0]])
            raise ValueError(f"{what} {point[0]:g},{point[1]:g} is off the map (x in [{x0:g}, {x1:g}), "
                             f"y in [{y0:g}, {y1:g}) m)")
        return cell_at((x, y))

    def _scale(self, what: str) -> float:
        if self.resolution is None:
            raise ValueError(f"{what}: the map {self.name} has no scale (only ROS .yaml maps have one)")
        return self.resolution


def locate(path: str | Path, folder: Path = MAPS) -> Path:
    """``path`` as given, or, for a bare file name that is not in the current folder, the shipped file
    of that name in ``folder``: the example maps (``--map maze.png``), or their ``scenarios``."""
    path = Path(path)
    if not path.exists() and not path.is_absolute() and len(path.parts) == 1 and (folder / path).exists():
        return folder / path
    return path


def load_map(path: str | Path, *, threshold: int = 128, invert: bool = False, unknown: str = "blocked") -> GridMap:
    """Read a map: an image (PNG, JPG, BMP, PGM/PPM, TIFF), a Moving AI ``.map``, a ROS map_server
    ``.yaml`` (``rosmap.py``) or a numpy ``.npy`` grid (bool, True = free, or 0/255).

    Images: colour is converted to grayscale, transparent pixels count as white, 16-bit images are
    scaled to 8 bits. A pixel darker than ``threshold`` is an obstacle, one at ``FREE_LEVEL`` (206) or
    lighter is free, and the grey between is unknown (``invert=True``: the same on 255 - gray). So a
    black-and-white map has no unknown cell, and ROS's unknown grey 205 is unknown without its YAML.
    ``unknown``: "blocked" (default: the planner never crosses space nobody has seen) or "free".
    Raises :class:`MapError` for a missing, empty, unreadable or malformed file, a zero-size image,
    or a map with no free cell.
    """
    path = Path(path)
    if not path.exists():
        raise MapError(path, "no such file")
    if path.is_dir():
        raise MapError(path, "is a directory, not a map file")
    if path.stat().st_size == 0:
        raise MapError(path, "empty file")
    if not 0 <= threshold <= 256:
        raise MapError(path, f"threshold {threshold} outside 0..256")
    if unknown not in UNKNOWN_POLICIES:
        raise MapError(path, f"unknown must be one of {', '.join(UNKNOWN_POLICIES)}, got {unknown!r}")
    scale = {}
    suffix = path.suffix.lower()
    if suffix == ".map":
        free = parse_map(path)
        free, seen = (~free, None) if invert else (free, None)
    elif suffix == ".npy":
        free, seen = _npy(path), None
        free = ~free if invert else free
    elif suffix in (".yaml", ".yml"):
        from mnhs_taichi.maps import rosmap

        meta = rosmap.read_yaml(path)
        occupancy = rosmap.occupancy(_to_uint8(_decode(meta["image"])), meta["mode"], meta["negate"],
                                     meta["occupied_thresh"], meta["free_thresh"])
        free, seen = (occupancy >= 0) & (occupancy < rosmap.OCCUPIED), occupancy == rosmap.UNKNOWN
        scale = {"resolution": meta["resolution"], "origin": meta["origin"]}
    else:
        gray = _to_gray8(_decode(path))
        if invert:
            gray = 255 - gray
        free, seen = gray >= max(threshold, FREE_LEVEL), (gray >= threshold) & (gray < FREE_LEVEL)
    if free.size == 0:
        raise MapError(path, "zero-size map")
    if seen is not None and not seen.any():
        seen = None
    traversable = free | seen if unknown == "free" and seen is not None else free
    if not traversable.any():
        raise MapError(path, "the map has no free cell" + (" (its unknown cells count as blocked; "
                                                           "--unknown free lets the planner cross them)"
                                                           if seen is not None else ""))
    return GridMap(free=traversable, name=path.stem, unknown=seen, **scale)


def _npy(path: Path) -> np.ndarray:
    """A 2-D occupancy grid saved by numpy: bool (True = free) or 0/255 (255 = free), no pickles."""
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")
    except (ValueError, OSError, EOFError) as error:
        raise MapError(path, f"not a readable .npy array ({cut(str(error).splitlines()[0])})") from None
    if array.ndim != 2:
        raise MapError(path, f"a .npy map must be a 2-D array, got shape {array.shape}")
    _check_size(path, array.shape[1], array.shape[0])
    if array.dtype == np.bool_:
        return np.array(array)
    if np.issubdtype(array.dtype, np.integer) and np.isin(np.unique(array), (0, 255)).all():
        return np.array(array) == 255
    raise MapError(path, f"a .npy map must be bool (True = free) or 0/255 (255 = free), got {array.dtype}")


def example(name: str) -> Path:
    """The path of a shipped example map by name (``example("maze")`` -> ``maps/maze.png``), from any
    folder: ``load_map(example("maze"))``."""
    for candidate in (MAPS / name, *(MAPS / f"{name}{suffix}" for suffix in (".yaml", ".png", ".map"))):
        if candidate.is_file():   # a ROS map's YAML before its image
            return candidate
    shipped = sorted({p.stem for p in MAPS.glob("*") if p.suffix.lower() in (".png", ".yaml", ".map")})
    raise MapError(name, f"no such example map (shipped: {', '.join(shipped)})")


def _decode(path: Path) -> np.ndarray:
    """The image at ``path`` as OpenCV decodes it, unchanged (depth and channels kept)."""
    import cv2

    data = np.fromfile(path, dtype=np.uint8)
    if data[:8].tobytes() == b"\x89PNG\r\n\x1a\n" and data[12:16].tobytes() == b"IHDR":   # the size, before decoding
        width, height = (int.from_bytes(data[k:k + 4].tobytes(), "big") for k in (16, 20))
        _check_size(path, width, height)
    # OpenCV and libpng log their own decoder complaints; the MapError below says it in one line.
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        with silenced_stderr():
            image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    except (MemoryError, cv2.error):
        raise MapError(path, "too large to decode in this machine's memory") from None
    finally:
        cv2.utils.logging.setLogLevel(level)
    if image is None:
        raise MapError(path, "not a readable image (corrupt, or a format OpenCV cannot decode)")
    if image.size == 0 or 0 in image.shape[:2]:
        raise MapError(path, "zero-size image")
    _check_size(path, image.shape[1], image.shape[0])
    return image


def _check_size(path: Path, width: int, height: int) -> None:
    if width * height > MAX_CELLS:
        raise MapError(path, f"{width} x {height} px is more than the {MAX_CELLS:,} cells a map may have")


def _to_uint8(image: np.ndarray) -> np.ndarray:
    """Any OpenCV image depth (8/16-bit, float) as 8 bits, the channels kept."""
    if image.dtype == np.uint16:
        return (image / 257.0).round().astype(np.uint8)
    if image.dtype != np.uint8:
        image = np.clip(image.astype(np.float64) * (255.0 if image.max() <= 1.0 else 1.0), 0, 255)
        return image.round().astype(np.uint8)
    return image


def _to_gray8(image: np.ndarray) -> np.ndarray:
    """Any OpenCV image (gray, BGR, BGRA; 8/16-bit, float) as 8-bit gray, alpha over white."""
    import cv2

    image = _to_uint8(image)
    if image.ndim == 2:
        return image
    channels = image.shape[2]
    if channels == 1:
        return image[:, :, 0]
    if channels == 4:
        alpha = image[:, :, 3:4].astype(np.float64) / 255.0
        white = np.full_like(image[:, :, :3], 255, dtype=np.float64)
        image = (image[:, :, :3] * alpha + white * (1.0 - alpha)).round().astype(np.uint8)
    return cv2.cvtColor(image[:, :, :3], cv2.COLOR_BGR2GRAY)
