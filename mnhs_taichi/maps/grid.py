"""Grid helpers: robot-radius inflation, start/goal resolution, cell centres (SPEC, "Geometry")."""

import numpy as np

from mnhs_taichi.errors import EndpointError
from mnhs_taichi.maps import GridMap


def inflate(free: np.ndarray, radius: float) -> np.ndarray:
    """Grow the obstacles of ``free`` (H, W) bool by a robot radius ``radius`` px, exactly.

    A cell stays free when its whole square keeps at least ``radius`` from every obstacle square
    (the outside of the map included). Then a segment that the line-of-sight rule passes on the
    grown grid stays inside free squares, so every point of it keeps ``radius``: the robot disc
    never overlaps an obstacle. Between two grid squares the distance is that of their nearest
    corners, so it is one exact Euclidean distance transform (OpenCV) over the lattice of cell
    corners, from every corner of an obstacle square. ``radius = 0`` returns a copy of ``free``.
    """
    import cv2

    if radius < 0:
        raise ValueError(f"robot radius must be >= 0, got {radius}")
    free = np.asarray(free, dtype=bool)
    if radius == 0:
        return free.copy()
    blocked = np.pad(~free, 1, constant_values=True)           # the outside is obstacle
    corner = np.zeros((blocked.shape[0] + 1, blocked.shape[1] + 1), dtype=bool)
    for dy in (0, 1):
        for dx in (0, 1):
            corner[dy:dy + blocked.shape[0], dx:dx + blocked.shape[1]] |= blocked
    distance = cv2.distanceTransform((~corner).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    # Squared distances between lattice points are integers: rounding makes the comparison exact
    # wherever it matters (distances near the radius).
    squared = np.rint(distance.astype(np.float64) ** 2)
    nearest = np.minimum(np.minimum(squared[:-1, :-1], squared[:-1, 1:]), np.minimum(squared[1:, :-1], squared[1:, 1:]))
    return nearest[1:-1, 1:-1] >= radius * radius - 1e-9   # touching at exactly the radius is allowed


def cell_centre(cell) -> np.ndarray:
    """The centre (x + 0.5, y + 0.5) of integer cell (x, y), float64 px."""
    return np.asarray(cell, dtype=np.float64) + 0.5


def nearest_free_cell(free: np.ndarray, corner) -> tuple[int, int]:
    """The free cell (x, y) whose centre is nearest the point ``corner`` (x, y) px; ties in row order.

    Searches a window around ``corner`` that doubles until it holds a free cell, then once more out
    to that cell's distance, so a large map is not scanned whole.
    """
    height, width = free.shape
    cx, cy = float(corner[0]), float(corner[1])
    size = 8
    while True:
        found = _nearest_in_window(free, cx, cy, size)
        if found is not None or size > max(height, width) * 2:
            break
        size *= 2
    if found is None:
        raise EndpointError("the map has no free cell")
    exact = _nearest_in_window(free, cx, cy, int(np.ceil(found[2])) + 1)
    return exact[0], exact[1]


def _nearest_in_window(free: np.ndarray, cx: float, cy: float, radius: int):
    """(x, y, distance) of the nearest free cell with centre within ``radius`` px of (cx, cy), per axis."""
    height, width = free.shape
    x0, x1 = max(0, int(cx) - radius), min(width, int(cx) + radius + 1)
    y0, y1 = max(0, int(cy) - radius), min(height, int(cy) + radius + 1)
    rows, cols = np.nonzero(free[y0:y1, x0:x1])
    if rows.size == 0:
        return None
    rows, cols = rows + y0, cols + x0
    distance = np.hypot(cols + 0.5 - cx, rows + 0.5 - cy)
    k = int(np.argmin(distance))
    return int(cols[k]), int(rows[k]), float(distance[k])


def check_cell(free: np.ndarray, cell, role: str, base_free: np.ndarray | None = None,
               unknown: np.ndarray | None = None) -> tuple[int, int]:
    """Validate an explicit start or goal ``cell`` (x, y) against ``free``; returns it as ints.

    ``base_free`` is the grid before inflation, so the message can say whether the cell is an
    obstacle or only too close to one for the robot's radius; ``unknown`` the map's unknown cells,
    so it can say that the cell is unknown space instead.
    """
    x, y = (int(v) for v in cell)
    height, width = free.shape
    if not (0 <= x < width and 0 <= y < height):
        raise EndpointError(f"{role} ({x},{y}) is off the map ({width}x{height} cells)")
    if not free[y, x]:
        if base_free is not None and base_free[y, x]:
            raise EndpointError(f"{role} ({x},{y}) is within the robot radius of an obstacle")
        if unknown is not None and unknown[y, x]:
            raise EndpointError(f"{role} ({x},{y}) is in unknown space (--unknown free lets the planner cross it)")
        raise EndpointError(f"{role} ({x},{y}) is inside an obstacle")
    return x, y


def resolve_endpoints(free: np.ndarray, start=None, goal=None, base_free=None, unknown=None) -> tuple[tuple, tuple]:
    """Start and goal cells (x, y): explicit ones validated, None -> the defaults.

    Default start: the free cell nearest the top-left corner; default goal: the free cell nearest
    the bottom-right corner (the paper's setting). On a map whose two corner cells are not both free
    (a maze with a frame, most robot maps) they are looked for within one 4-connected free region,
    so that they are connected: the region of the endpoint that was given, else the largest one.
    """
    height, width = free.shape
    if start is not None:
        start = check_cell(free, start, "start", base_free, unknown)
    if goal is not None:
        goal = check_cell(free, goal, "goal", base_free, unknown)
    region = free
    if (start is None or goal is None) and not (free[0, 0] and free[-1, -1]):
        region = free_region(free, start if start is not None else goal)
    if start is None:
        start = nearest_free_cell(region, (0.0, 0.0))
    if goal is None:
        goal = nearest_free_cell(region, (float(width), float(height)))
    return start, goal


def free_region(free: np.ndarray, cell=None) -> np.ndarray:
    """(H, W) bool: the 4-connected free region of ``cell`` (x, y), or the largest one for None."""
    import cv2

    count, labels = cv2.connectedComponents(np.asarray(free, dtype=np.uint8), connectivity=4, ltype=cv2.CV_32S)
    if cell is not None:
        label = labels[cell[1], cell[0]]
    else:
        label = 1 + int(np.argmax(np.bincount(labels.ravel(), minlength=count)[1:]))
    return labels == label


def clearance(free: np.ndarray) -> np.ndarray:
    """(H, W) float32: each cell centre's exact Euclidean distance to the nearest obstacle cell
    centre, cells outside the map counting as obstacles (OpenCV's distance transform, 0 on obstacles)."""
    import cv2

    padded = np.pad(np.asarray(free, dtype=np.uint8), 1, constant_values=0)
    distance = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.ascontiguousarray(distance[1:-1, 1:-1], dtype=np.float32)


def without_holes(free: np.ndarray) -> bool:
    """Do the free cells of ``free`` (bool, or a padded uint8 grid, 1 = free) enclose no obstacle,
    its obstacle cells and the outside one piece (cells that touch at a corner joined: a path cannot
    pass between them, SPEC's corner rule)? Then every path between two cells is in one class."""
    import cv2

    outside = np.pad(np.asarray(free) == 0, 1, constant_values=True)
    count, _ = cv2.connectedComponents(outside.astype(np.uint8), connectivity=8)
    return count == 2   # the free cells (label 0) and one obstacle


def convex_corners(free: np.ndarray) -> np.ndarray:
    """(H + 1, W + 1, 2) int8: at [y, x], for the lattice point (x, y) of ``free`` (H, W), the
    direction (sx, sy) = (+-1, +-1) from it to its one blocked cell where it is a convex obstacle
    corner (exactly one of its four cells blocked, the outside of the map counted blocked), else
    (0, 0). The corners a shortest path bends at (SPEC, "Engine"). Bytes, not words: a 1000 x 1000
    grid in a few ms (the exact planner's and refinement's first look at a map)."""
    blocked = np.pad(~np.asarray(free, dtype=bool), 1, constant_values=True).view(np.int8)
    up_left, up_right = blocked[:-1, :-1], blocked[:-1, 1:]
    down_left, down_right = blocked[1:, :-1], blocked[1:, 1:]
    convex = up_left + up_right + down_left + down_right == 1
    out = np.zeros((*convex.shape, 2), dtype=np.int8)
    out[..., 0] = np.where(convex, down_right + up_right - up_left - down_left, np.int8(0))
    out[..., 1] = np.where(convex, down_left + down_right - up_left - up_right, np.int8(0))
    return out


def as_grid_map(m) -> GridMap:
    """A :class:`GridMap`, or a 2-D bool array as one (named "array")."""
    if isinstance(m, GridMap):
        return m
    array = np.asarray(m)
    if array.ndim != 2 or array.dtype != np.bool_ or 0 in array.shape:
        raise ValueError(f"the map must be a GridMap or a non-empty 2-D bool array, got {array.dtype} "
                         f"{array.shape}")
    return GridMap(free=array, name="array")


NOT_CONNECTED = "start and goal are not connected"   # the note every planner gives


_BLOCK = 4   # cells per side of the blocks that connected() tries first


def connected(free: np.ndarray, a, b) -> bool:
    """Can a point robot get from cell ``a`` to cell ``b`` (x, y) on ``free`` at all?

    Free cells connect through a shared edge only: a shared corner alone touches the two other
    cells, and where one of them is an obstacle that corner is closed (SPEC's corner rule). So the
    4-connected components of the free cells (OpenCV) are exactly the reachable regions. The
    blocks are asked first (:func:`blocks_connected`, a sixteenth of the cells); only where they
    cannot tell does the flood fill run on the cells themselves.
    """
    (ax, ay), (bx, by) = a, b
    if not (free[ay, ax] and free[by, bx]):
        return False
    return blocks_connected(free, a, b) or bool(_flooded(free, a)[by, bx])


def blocks_connected(free: np.ndarray, a, b, block: int = _BLOCK) -> bool:
    """True when the ``block`` x ``block`` blocks that hold cells ``a`` and ``b`` are wholly free and
    joined by wholly free blocks, edge to edge: then a and b are connected (the cells of a free
    block are, and two free blocks side by side share a whole edge of free cells). False says
    nothing: the cells may still be connected through blocks that are not wholly free."""
    height, width = free.shape
    if height < 4 * block or width < 4 * block:
        return False   # too few blocks to be worth it
    coarse = coarse_grid(free, block)
    (ax, ay), (bx, by) = (int(a[0]) // block, int(a[1]) // block), (int(b[0]) // block, int(b[1]) // block)
    return bool(coarse[ay, ax] and coarse[by, bx] and _flooded(coarse, (ax, ay))[by, bx])


def _flooded(free: np.ndarray, a) -> np.ndarray:
    """(H, W) uint8 view, nonzero on the cells 4-connected to cell ``a`` (x, y) over free cells: one
    flood fill (equal values only) that touches a's region alone."""
    import cv2

    height, width = free.shape
    mask = np.zeros((height + 2, width + 2), dtype=np.uint8)
    # The grid as bytes: a view where OpenCV takes one (a mask-only fill leaves the image as it is).
    viewed = free.dtype == np.bool_ and free.flags.c_contiguous and free.flags.writeable
    image = free.view(np.uint8) if viewed else np.ascontiguousarray(free, dtype=np.uint8)
    cv2.floodFill(image, mask, (int(a[0]), int(a[1])), 1, 0, 0, flags=4 | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    return mask[1:-1, 1:-1]


def coarse_grid(free: np.ndarray, factor: int) -> np.ndarray:
    """(ceil(H/k), ceil(W/k)) bool: a coarse cell is free when all its k x k pixels are (a block
    that the map's edge cuts is not)."""
    height, width = free.shape
    rows, cols = -(-height // factor), -(-width // factor)
    padded = np.zeros((rows * factor, cols * factor), dtype=bool)
    padded[:height, :width] = free
    # The rows of each block ANDed together, then the columns: k - 1 passes over strided views each,
    # some 20 times faster on a 1000 x 1000 map than numpy's .all over the blocks' two axes.
    strips = padded[0::factor]
    for i in range(1, factor):
        strips = strips & padded[i::factor]
    coarse = strips[:, 0::factor]
    for i in range(1, factor):
        coarse = coarse & strips[:, i::factor]
    return np.ascontiguousarray(coarse)


def problem_grid(base_free: np.ndarray, radius: float, start=None, goal=None, unknown=None):
    """The grid a planner plans on (obstacles grown by ``radius``) and the start and goal cells on it
    (explicit ones checked, None -> the defaults). Raises :class:`EndpointError`."""
    free = inflate(base_free, radius)
    if radius > 0 and not free.any():
        raise EndpointError(f"radius {radius:g}: no free cell is left on the map after inflation")
    start, goal = resolve_endpoints(free, start, goal, base_free=base_free, unknown=unknown)
    return free, start, goal
