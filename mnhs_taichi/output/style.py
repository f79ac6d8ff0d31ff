"""How the outputs draw a run: the map's shades and the colours of its parts (RGBA), shared by the
Rerun recordings and the PNG pictures."""

import numpy as np

OBSTACLE, INFLATED, UNKNOWN, FREE = 35, 120, 180, 238
COLOURS = {
    "population": (90, 140, 255, 110),
    "waypoints": (255, 190, 0, 255),
    "edges": (60, 190, 110, 150),
    "path": (235, 40, 60, 255),
    "final": (255, 60, 30, 255),
    "start": (40, 200, 70, 255),
    "goal": (220, 40, 220, 255),
    "robot": (255, 140, 0, 255),
    "obstacle": (70, 110, 200, 200),
    "trail": (255, 170, 60, 200),
}


def map_image(base_free: np.ndarray, free: np.ndarray, unknown: np.ndarray | None = None) -> np.ndarray:
    """(H, W) uint8: obstacles dark, the robot-radius margin mid grey, unknown space a lighter grey
    (whether or not the planner may cross it), free space light."""
    image = np.full(base_free.shape, FREE, dtype=np.uint8)
    image[~free] = INFLATED
    image[~base_free] = OBSTACLE
    if unknown is not None:
        image[unknown] = UNKNOWN
    return image
