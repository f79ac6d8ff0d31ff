"""Maps and grids: image, Moving AI and ROS map_server files read into one occupancy grid
(``loading``, ``movingai``, ``rosmap``), the grid helpers (``grid``: robot-radius inflation,
endpoints, connectivity, clearance) and the pixel/metre frames (``frames``).

Imports numpy, OpenCV and PyYAML only: nothing here knows Taichi, Rerun or the planners.
"""

from mnhs_taichi.maps.loading import FREE_LEVEL, MAPS, UNKNOWN_POLICIES, GridMap, example, load_map, locate  # noqa: F401
