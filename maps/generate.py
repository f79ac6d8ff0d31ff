"""Make the example maps in this folder. Deterministic: running it again writes identical files.

    python maps/generate.py               # writes maps/*.png, maps/lab.pgm and maps/lab.yaml
    python maps/generate.py --scenarios   # and scenarios/crowd100.toml, crowd1000.toml and city.toml

Black (0) = obstacle, white (255) = free. All are 1000 px wide; the start is the free cell nearest
the top-left corner and the goal the one nearest the bottom-right, as in the paper (section VI).
``lab`` is a robot's map as ROS's map_server keeps it: a PGM of 0 = occupied, 254 = free and
205 = unknown beside its YAML (0.05 m per px).
"""

import sys
from pathlib import Path

import cv2
import numpy as np

SIZE = 1000

# Axis-aligned obstacle rectangles (x0, y0, x1, y1) px, x1/y1 exclusive. None touch each other,
# so the exact any-angle optimum is a visibility graph over their corners.
RECTANGLES = {
    "no_obstacle": [],
    "one_obstacle": [(250, 380, 700, 620)],
    "complex_1": [(150, 100, 300, 350), (400, 250, 550, 600), (650, 500, 900, 650),
                  (200, 650, 450, 800), (700, 150, 850, 350), (550, 800, 750, 950)],
    "complex_2": [(100, 200, 400, 260), (480, 80, 540, 520), (250, 400, 420, 700), (600, 600, 950, 680),
                  (700, 300, 780, 560), (150, 800, 600, 860), (820, 750, 880, 980)],
    "switchback": [(0, 150, 900, 190), (100, 330, 1000, 370), (0, 510, 900, 550), (100, 690, 1000, 730),
                   (0, 860, 900, 900)],
    "far_gap": [(470, 90, 530, 1000)],
}

# The paper's figure 1(a): 1 = path, 0 = wall; 9 rows of 10 cells, scaled to 100 px a cell.
FIGURE1 = """\
1111111111
1000000001
1111111101
1000000101
1111110101
1000010101
1111010101
1000000000
1111111111"""


def rectangles_map(rects) -> np.ndarray:
    image = np.full((SIZE, SIZE), 255, dtype=np.uint8)
    for x0, y0, x1, y1 in rects:
        image[y0:y1, x0:x1] = 0
    return image


def figure1_map(cell: int = 100) -> np.ndarray:
    grid = np.array([[int(ch) for ch in row] for row in FIGURE1.splitlines()], dtype=np.uint8)
    return np.kron(grid * 255, np.ones((cell, cell), dtype=np.uint8))


def maze_map(cells: int = 14, pitch: int = 70, wall: int = 20, seed: int = 7) -> np.ndarray:
    """A perfect maze by randomised depth-first search: corridors ``pitch - wall`` px wide."""
    rng = np.random.default_rng(seed)
    image = np.zeros((cells * pitch + wall, cells * pitch + wall), dtype=np.uint8)
    visited = np.zeros((cells, cells), dtype=bool)

    def carve(r, c):
        y, x = wall + r * pitch, wall + c * pitch
        image[y:y + pitch - wall, x:x + pitch - wall] = 255

    stack = [(0, 0)]
    visited[0, 0] = True
    carve(0, 0)
    while stack:
        r, c = stack[-1]
        options = [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= r + dr < cells and 0 <= c + dc < cells and not visited[r + dr, c + dc]]
        if not options:
            stack.pop()
            continue
        nr, nc = options[rng.integers(len(options))]
        visited[nr, nc] = True
        carve(nr, nc)
        y0 = wall + min(r, nr) * pitch
        x0 = wall + min(c, nc) * pitch
        if nr != r:
            image[y0:y0 + 2 * pitch - wall, x0:x0 + pitch - wall] = 255
        else:
            image[y0:y0 + pitch - wall, x0:x0 + 2 * pitch - wall] = 255
        stack.append((nr, nc))
    return image


LAB_YAML = """\
image: lab.pgm
resolution: 0.05
origin: [-6.0, -5.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
"""


def lab_map() -> np.ndarray:
    """A 240 x 200 px (12 x 10 m) lab as a robot mapped it: two rooms and a corridor seen, the rest
    unknown, an unexplored pocket inside; 0 occupied, 254 free, 205 unknown."""
    image = np.full((200, 240), 205, dtype=np.uint8)
    image[30:170, 20:220] = 254                      # what the robot has seen
    image[30:34, 20:220] = image[166:170, 20:220] = 0  # outer walls
    image[30:170, 20:24] = image[30:170, 216:220] = 0
    image[34:120, 110:114] = 0                        # the wall between the two rooms, a door below
    image[96:100, 24:80] = 0                          # a corridor wall with a gap
    image[96:100, 96:110] = 0
    image[120:150, 150:190] = 205                     # an unexplored pocket in the right room
    image[60:70, 160:175] = 0                         # a cabinet
    return image


def corridor_map() -> np.ndarray:
    """A corridor 40 px wide across the map at y = 480..520, with a pocket 80 x 60 px off its upper
    side at x = 460..540: the only place where two can pass (``scenarios/corridor.toml``)."""
    image = np.zeros((SIZE, SIZE), np.uint8)
    image[480:520, :] = 255
    image[420:480, 460:540] = 255
    return image


def all_maps() -> dict[str, np.ndarray]:
    """Every example map by name, (H, W) uint8, 0 = obstacle, 255 = free."""
    maps = {name: rectangles_map(rects) for name, rects in RECTANGLES.items()}
    maps["figure1_maze"] = figure1_map()
    maps["maze"] = maze_map()
    maps["corridor"] = corridor_map()
    return maps


def crowd_scenario(count: int = 100, seed: int = 100, radii: tuple[int, int] = (8, 15), robot: float = 5.0) -> str:
    """``scenarios/crowd100.toml`` (and ``crowd1000.toml``): ``count`` walkers on complex_1, radius
    ``radii[0]`` to ``radii[1] - 1`` px, each back and forth along a straight stretch of free floor
    (clear of the rectangles by its radius), none near the start; the robot's radius ``robot`` px."""
    from mnhs_taichi import Problem
    from mnhs_taichi.geometry import validate_path

    rng = np.random.default_rng(seed)
    free = rectangles_map(RECTANGLES["complex_1"]) >= 128
    lines = [f"# {count} people on complex_1, each walking back and forth along a stretch of free floor",
             f"# (made by python maps/generate.py --scenarios, seed {seed}).",
             'map = "complex_1.png"', "start = [20, 20]", "goal = [979, 979]", "",
             "[robot]", f"radius = {robot:.1f}", "speed = 150.0", "", "[sim]", "dt = 0.05", "time_limit = 60.0", "seed = 0"]
    grown = {}
    while count:
        radius = float(rng.integers(*radii))
        grown.setdefault(radius, Problem.build(free, radius).grown)
        a, b = rng.uniform(0, SIZE, 2), rng.uniform(0, SIZE, 2)
        if np.hypot(*(b - a)) < 80 or min(np.hypot(*(a - 20)), np.hypot(*(b - 20))) < 120:
            continue
        if not validate_path(grown[radius], np.array([a, b])):
            continue
        lines += ["", "[[obstacles]]", 'shape = "disc"', f"radius = {radius:g}",
                  f"path = [[{a[0]:.0f}, {a[1]:.0f}], [{b[0]:.0f}, {b[1]:.0f}]]",
                  f"speed = {rng.uniform(30, 70):.0f}.0", f"phase = {rng.uniform(0, 10):.1f}"]
        count -= 1
    return "\n".join(lines) + "\n"


def city_scenario(count: int = 20, seed: int = 20) -> str:
    """``scenarios/city.toml``: ``count`` cars on the Moving AI street map Berlin_0_256, each back and
    forth along the shortest route between two random street points (the exact planner's)."""
    from mnhs_taichi import EndpointError, PlannerConfig, load_map, plan

    rng = np.random.default_rng(seed)
    city = load_map(Path(__file__).resolve().parent / "Berlin_0_256.map")
    cells = np.argwhere(city.free)
    lines = ["# Twenty cars on the streets of a Moving AI city map (Berlin_0_256, 256 x 256), each back and",
             f"# forth along the shortest route between two street points (python maps/generate.py --scenarios, seed {seed}).",
             'map = "Berlin_0_256.map"', "start = [9, 25]", "goal = [245, 251]", "",
             "[robot]", "radius = 1.0", "speed = 20.0", "", "[sim]", "dt = 0.1", "time_limit = 60.0", "seed = 0"]
    while count:
        (ya, xa), (yb, xb) = cells[rng.choice(len(cells), 2, replace=False)]
        if min(np.hypot(xa - 9, ya - 25), np.hypot(xb - 9, yb - 25)) < 25 or np.hypot(xb - xa, yb - ya) < 40:
            continue
        try:
            route = plan(city, (int(xa), int(ya)), (int(xb), int(yb)), PlannerConfig(planner="exact", radius=2.5))
        except EndpointError:   # a point too near a wall for a car
            continue
        if not route.feasible:
            continue
        points = ", ".join(f"[{x:.1f}, {y:.1f}]" for x, y in route.path)
        lines += ["", "[[obstacles]]", 'shape = "disc"', "radius = 2.0", f"path = [{points}]",
                  f"speed = {rng.uniform(6, 12):.0f}.0", f"phase = {rng.uniform(0, 20):.1f}"]
        count -= 1
    return "\n".join(lines) + "\n"


def preview(maps: dict[str, np.ndarray], tile: int = 200) -> np.ndarray:
    """All maps side by side, ``tile`` px each, labelled, for maps/README.md."""
    tiles = []
    for name, image in maps.items():
        small = cv2.resize(image, (tile, int(round(tile * image.shape[0] / image.shape[1]))),
                           interpolation=cv2.INTER_AREA)
        canvas = np.full((tile + 24, tile + 8), 160, np.uint8)
        canvas[4:4 + small.shape[0], 4:4 + tile] = small
        cv2.putText(canvas, name, (6, tile + 19), cv2.FONT_HERSHEY_SIMPLEX, 0.45, 0, 1, cv2.LINE_AA)
        tiles.append(canvas)
    tiles += [np.full_like(tiles[0], 160)] * (-len(tiles) % 4)   # the last row filled out
    rows = [np.hstack(tiles[i:i + 4]) for i in range(0, len(tiles), 4)]
    return np.vstack(rows)


def scenarios(folder: Path) -> None:
    """The generated scenarios (Taichi runs for the city's routes)."""
    import mnhs_taichi

    mnhs_taichi.init("cpu")
    made = (("crowd100", crowd_scenario()), ("crowd1000", crowd_scenario(1000, 1000, (2, 4), 3.0)), ("city", city_scenario()))
    for name, text in made:
        (folder / "scenarios" / f"{name}.toml").write_text(text)
        print(f"{folder / 'scenarios' / name}.toml")


def main(folder: Path) -> None:
    maps = all_maps()
    for name, image in maps.items():
        path = folder / f"{name}.png"
        cv2.imwrite(str(path), image)
        print(f"{path}: {image.shape[1]}x{image.shape[0]}")
    cv2.imwrite(str(folder / "preview.png"), preview(maps))
    cv2.imwrite(str(folder / "lab.pgm"), lab_map())
    (folder / "lab.yaml").write_text(LAB_YAML)
    print(f"{folder / 'lab.yaml'}: {folder / 'lab.pgm'} 240x200, 0.05 m/px")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--scenarios"]
    here = Path(args[0]) if args else Path(__file__).resolve().parent
    main(here)
    if "--scenarios" in sys.argv[1:]:
        scenarios(here)
