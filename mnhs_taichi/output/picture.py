"""A picture of a run without Rerun (``--png``, ``PlanResult.to_png``): the map with its robot-radius
margin and unknown space, the path, start and goal; for a scenario the robot's trajectory and the
obstacles' routes. Drawn with OpenCV; a map over ``LONGEST`` px on its long side is scaled down,
a small one up, so lines stay readable."""

from pathlib import Path

import numpy as np

from mnhs_taichi.output.files import write_atomic
from mnhs_taichi.output.style import COLOURS, map_image

LONGEST = 1600   # px on the picture's long side at most
SHORTEST = 600   # and at least, for small maps


def _canvas(problem) -> tuple[np.ndarray, float]:
    import cv2

    gray = map_image(problem.free, problem.grown, problem.map.unknown)
    scale = min(LONGEST / max(gray.shape), max(1.0, SHORTEST / max(gray.shape)))
    size = (max(1, round(gray.shape[1] * scale)), max(1, round(gray.shape[0] * scale)))
    interpolation = cv2.INTER_AREA if scale < 1 else cv2.INTER_NEAREST
    return cv2.cvtColor(cv2.resize(gray, size, interpolation=interpolation), cv2.COLOR_GRAY2BGR), scale


def _bgr(name: str) -> tuple[int, int, int]:
    r, g, b, _ = COLOURS[name]
    return int(b), int(g), int(r)


def _line(image, points: np.ndarray, scale: float, colour: str, width: int) -> None:
    import cv2

    if len(points) >= 2:
        pixels = np.round(np.asarray(points, dtype=np.float64) * scale * 16).astype(np.int32)   # 4 bits of subpixel
        cv2.polylines(image, [pixels.reshape(-1, 1, 2)], False, _bgr(colour), width, cv2.LINE_AA, shift=4)


def _ends(image, problem, scale: float) -> None:
    import cv2

    radius = max(4, round(6 * max(image.shape[:2]) / 1000))
    for name, point in (("start", problem.source), ("goal", problem.target)):
        centre = tuple(int(v) for v in np.round(np.asarray(point) * scale))
        cv2.circle(image, centre, radius, _bgr(name), -1, cv2.LINE_AA)


def plan_picture(problem, path: np.ndarray) -> np.ndarray:
    """(h, w, 3) uint8 BGR: the problem's map with ``path`` (K, 2) px (empty: no path) drawn on it."""
    image, scale = _canvas(problem)
    width = max(2, round(3 * max(image.shape[:2]) / 1000))
    _line(image, path, scale, "final", width)
    _ends(image, problem, scale)
    return image


def sim_picture(problem, scenario, trajectory: np.ndarray) -> np.ndarray:
    """A scenario run: every obstacle's route (thin), the robot's trajectory (rows t, x, y), the ends."""
    image, scale = _canvas(problem)
    width = max(2, round(3 * max(image.shape[:2]) / 1000))
    for ob in scenario.obstacles:
        route = ob.path if ob.mode == "pingpong" or len(ob.path) < 2 else np.vstack([ob.path, ob.path[:1]])
        _line(image, route, scale, "obstacle", 1)
    _line(image, trajectory[:, 1:], scale, "robot", width)
    _ends(image, problem, scale)
    return image


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """The picture to ``path`` (.png), written whole and moved into place."""
    import cv2

    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"{path}: the picture could not be encoded")
    return write_atomic(path, data.tobytes())
