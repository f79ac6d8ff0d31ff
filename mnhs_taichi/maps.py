"""Map loading: image files and Moving AI ``.map`` files to one occupancy grid.

The grid is ``free[row, col]``, True = traversable (the paper's 1), False = obstacle (the paper's 0).
Image pixels darker than ``threshold`` (default 128 of 255) are obstacles. This is the only module
of the package that reads files.

Moving AI ``.map`` files are parsed by ``movingai.py``.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mnhs_taichi.errors import MapError
from mnhs_taichi.movingai import parse_map
from mnhs_taichi.stdio import silenced_stderr


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid: ``free`` bool (H, W), True = traversable; ``name`` is the file stem."""

    free: np.ndarray
    name: str = "map"

    def __post_init__(self):
        free = np.ascontiguousarray(self.free, dtype=bool)
        free.setflags(write=False)
        object.__setattr__(self, "free", free)

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    @property
    def height(self) -> int:
        return self.free.shape[0]

    @property
    def width(self) -> int:
        return self.free.shape[1]


def load_map(path: str | Path, *, threshold: int = 128, invert: bool = False) -> GridMap:
    """Read a map image (PNG, JPG, BMP, PGM/PPM, TIFF) or a Moving AI ``.map`` file.

    Colour images are converted to grayscale; transparent pixels count as white (free). Pixels with
    gray value < ``threshold`` are obstacles (``invert=True``: pixels >= threshold are). 16-bit images
    are scaled to 8 bits first. Raises :class:`MapError` for a missing, empty, unreadable or
    malformed file, a zero-size image, or a map with no free cell.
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
    if path.suffix.lower() == ".map":
        free = parse_map(path)
        if invert:
            free = ~free
    else:
        free = _read_image(path, threshold, invert)
    if free.size == 0:
        raise MapError(path, "zero-size map")
    if not free.any():
        raise MapError(path, "the map has no free cell")
    return GridMap(free=free, name=path.stem)


def _read_image(path: Path, threshold: int, invert: bool) -> np.ndarray:
    import cv2

    data = np.fromfile(path, dtype=np.uint8)
    # OpenCV and libpng log their own decoder complaints; the MapError below says it in one line.
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        with silenced_stderr():
            image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    finally:
        cv2.utils.logging.setLogLevel(level)
    if image is None:
        raise MapError(path, "not a readable image (corrupt, or a format OpenCV cannot decode)")
    if image.size == 0 or 0 in image.shape[:2]:
        raise MapError(path, "zero-size image")
    gray = _to_gray8(image)
    return gray >= threshold if not invert else gray < threshold


def _to_gray8(image: np.ndarray) -> np.ndarray:
    """Any OpenCV image (gray, BGR, BGRA; 8/16-bit, float) as 8-bit gray, alpha over white."""
    import cv2

    if image.dtype == np.uint16:
        image = (image / 257.0).round().astype(np.uint8)
    elif image.dtype != np.uint8:
        image = np.clip(image.astype(np.float64) * (255.0 if image.max() <= 1.0 else 1.0), 0, 255)
        image = image.round().astype(np.uint8)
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
