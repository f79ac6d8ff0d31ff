"""Map loading: every format to the same grid, Moving AI files, and a clear error for bad files."""

import cv2
import numpy as np
import pytest

from mnhs_taichi import GridMap, MapError, load_map


@pytest.fixture
def pattern() -> np.ndarray:
    """A 40 x 60 map (H x W) with walls, a lone pixel and a diagonal gap: True = free."""
    free = np.ones((40, 60), dtype=bool)
    free[5:35, 10:14] = False
    free[20, 30] = False
    free[10, 40] = free[11, 41] = False
    free[:, 59] = False
    return free


def gray(free: np.ndarray) -> np.ndarray:
    return np.where(free, 255, 0).astype(np.uint8)


@pytest.mark.parametrize("suffix", [".png", ".bmp", ".pgm", ".tif", ".tiff"])
def test_lossless_formats_load_to_the_same_grid(tmp_path, pattern, suffix):
    path = tmp_path / f"m{suffix}"
    assert cv2.imwrite(str(path), gray(pattern))
    m = load_map(path)
    assert m.shape == pattern.shape and m.name == "m"
    np.testing.assert_array_equal(m.free, pattern)


def test_colour_and_alpha_images_become_gray(tmp_path, pattern):
    colour = np.zeros(pattern.shape + (3,), np.uint8)
    colour[pattern] = (40, 220, 250)      # a light yellow-ish free colour (BGR), gray ~ 210
    colour[~pattern] = (90, 20, 10)       # dark blue obstacles, gray ~ 24
    cv2.imwrite(str(tmp_path / "c.png"), colour)
    cv2.imwrite(str(tmp_path / "c.ppm"), colour)
    rgba = np.zeros(pattern.shape + (4,), np.uint8)
    rgba[..., 3] = np.where(pattern, 0, 255)  # free pixels fully transparent (black, but see-through)
    cv2.imwrite(str(tmp_path / "a.png"), rgba)
    for name in ("c.png", "c.ppm", "a.png"):
        np.testing.assert_array_equal(load_map(tmp_path / name).free, pattern)


def test_sixteen_bit_image(tmp_path, pattern):
    cv2.imwrite(str(tmp_path / "deep.png"), np.where(pattern, 65535, 0).astype(np.uint16))
    np.testing.assert_array_equal(load_map(tmp_path / "deep.png").free, pattern)


def test_threshold_and_invert(tmp_path):
    # Below 128 an obstacle, from 206 (map_server's free_thresh) free, unknown between: blocked by default.
    image = np.array([[0, 127, 128, 205, 206, 255]], dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "t.png"), image)
    m = load_map(tmp_path / "t.png")
    np.testing.assert_array_equal(m.free, [[False, False, False, False, True, True]])
    np.testing.assert_array_equal(m.unknown, [[False, False, True, True, False, False]])
    np.testing.assert_array_equal(load_map(tmp_path / "t.png", unknown="free").free,
                                  [[False, False, True, True, True, True]])
    inverted = load_map(tmp_path / "t.png", invert=True)   # the same rule on 255 - gray = 255, 128, 127, 50, 49, 0
    np.testing.assert_array_equal(inverted.free, [[True, False, False, False, False, False]])
    np.testing.assert_array_equal(inverted.unknown, [[False, True, False, False, False, False]])


@pytest.mark.parametrize("quality", [30, 75, 95])
def test_jpeg_noise_does_not_invent_obstacles(tmp_path, quality):
    """Noise may move an edge by a pixel, never put an obstacle into open space."""
    from maps_fixture import paper_map

    free = paper_map("complex_1")
    path = tmp_path / "j.jpg"
    cv2.imwrite(str(path), gray(free), [cv2.IMWRITE_JPEG_QUALITY, quality])
    loaded = load_map(path).free
    far_from_obstacles = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5) > 2.5
    deep_in_obstacles = cv2.distanceTransform((~free).astype(np.uint8), cv2.DIST_L2, 5) > 2.5
    assert loaded[far_from_obstacles].all()
    assert not loaded[deep_in_obstacles].any()
    assert (loaded != free).mean() < 0.01


def test_movingai_map_matches_its_text(movingai):
    path = movingai / "den312d.map"
    m = load_map(path)
    rows = path.read_text().splitlines()
    height = int(rows[1].split()[1])
    width = int(rows[2].split()[1])
    body = rows[4:4 + height]
    assert m.shape == (height, width) == (81, 65)
    expected = np.array([[ch in ".GS" for ch in row] for row in body])
    np.testing.assert_array_equal(m.free, expected)


def test_movingai_crlf_file(movingai):
    raw = (movingai / "Berlin_0_256.map").read_bytes()
    assert b"\r\n" in raw
    m = load_map(movingai / "Berlin_0_256.map")
    assert m.shape == (256, 256)
    body = raw.decode().replace("\r", "").split("\n")[4:260]
    assert m.free.sum() == sum(row.count(".") + row.count("G") + row.count("S") for row in body)


def test_movingai_and_image_of_the_same_grid_agree(tmp_path, pattern):
    rows = ["".join("." if f else "@" for f in row) for row in pattern]
    text = f"type octile\nheight {pattern.shape[0]}\nwidth {pattern.shape[1]}\nmap\n" + "\n".join(rows) + "\n"
    (tmp_path / "g.map").write_text(text.replace("\n", "\r\n"))
    cv2.imwrite(str(tmp_path / "g.png"), gray(pattern))
    np.testing.assert_array_equal(load_map(tmp_path / "g.map").free, load_map(tmp_path / "g.png").free)


def movingai_text(body: str, height=2, width=3, kind="octile") -> str:
    return f"type {kind}\nheight {height}\nwidth {width}\nmap\n{body}"


@pytest.mark.parametrize("name, content, problem", [
    ("empty.png", b"", "empty file"),
    ("corrupt.png", b"\x89PNG\r\n\x1a\n this is not a png at all", "not a readable image"),
    ("text.jpg", b"hello", "not a readable image"),
    ("zero.pgm", b"P5\n0 0\n255\n", "not a readable image"),
    ("noheader.map", b"....\n....\n", "malformed .map header"),
    ("nomapline.map", b"type octile\nheight 2\nwidth 3\n", "missing the map line"),
    ("badheight.map", movingai_text("...\n...\n", height="two").encode(), "must be integers"),
    ("zerosize.map", movingai_text("", height=0).encode(), "zero-size map"),
    ("shortrow.map", movingai_text("...\n..\n").encode(), "row 2: 2 characters, expected 3"),
    ("fewrows.map", movingai_text("...\n").encode(), "header says 2 rows, file has 1"),
    ("extrarows.map", movingai_text("...\n...\n...\n").encode(), "header says 2 rows, file has 3"),
    ("terrain.map", movingai_text("..x\n...\n").encode(), "unknown terrain 'x'"),
    ("allblocked.map", movingai_text("@@@\nTTW\n").encode(), "no free cell"),
])
def test_bad_files_raise_one_clear_error(tmp_path, name, content, problem):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(MapError) as caught:
        load_map(path)
    message = str(caught.value)
    assert message.startswith(str(path)) and problem in message and "\n" not in message


def test_missing_file_and_black_image(tmp_path):
    with pytest.raises(MapError, match="no such file"):
        load_map(tmp_path / "absent.png")
    cv2.imwrite(str(tmp_path / "black.png"), np.zeros((5, 5), np.uint8))
    with pytest.raises(MapError, match="no free cell"):
        load_map(tmp_path / "black.png")
    assert issubclass(MapError, ValueError)


def test_grid_map_is_read_only():
    m = GridMap(free=np.ones((2, 2), bool))
    with pytest.raises(ValueError):
        m.free[0, 0] = False


def test_convex_corners_by_their_four_cells():
    from mnhs_taichi.maps.grid import convex_corners

    rng = np.random.default_rng(6)
    for _ in range(20):
        free = rng.random((rng.integers(1, 9), rng.integers(1, 9))) > 0.35
        height, width = free.shape
        got = convex_corners(free)
        assert got.shape == (height + 1, width + 1, 2)
        for y in range(height + 1):
            for x in range(width + 1):
                around = [(dx, dy) for dx in (-1, 1) for dy in (-1, 1)
                          if not (0 <= y + (dy - 1) // 2 < height and 0 <= x + (dx - 1) // 2 < width
                                  and free[y + (dy - 1) // 2, x + (dx - 1) // 2])]
                expected = around[0] if len(around) == 1 else (0, 0)   # the one blocked cell's direction
                assert tuple(got[y, x]) == expected, (free.astype(int), x, y)


def test_per_grid_answers_again_only_for_the_same_grid():
    from mnhs_taichi.maps import memo

    memo.forget()
    made = []

    def make(free):
        made.append(free.copy())
        return object()

    grids = [np.random.default_rng(k).random((9, 7)) < 0.5 for k in range(memo.KEEP + 1)]
    first = memo.per_grid("test", grids[0], make)
    assert memo.per_grid("test", grids[0].copy(), make) is first and len(made) == 1   # equal bytes: kept
    changed = grids[0].copy()
    changed[4, 3] = ~changed[4, 3]
    assert memo.per_grid("test", changed, make) is not first and len(made) == 2    # one cell changed
    assert memo.per_grid("other", grids[0], make) is not first                      # another kind
    assert memo.per_grid("test", grids[0].reshape(7, 9), make) is not first          # same bytes, another shape
    for grid in grids[1:]:   # the oldest grids of a kind go
        memo.per_grid("test", grid, make)
    assert memo.per_grid("test", grids[0], make) is not first
    memo.forget()
