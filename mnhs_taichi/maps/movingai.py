"""The Moving AI benchmark formats (Sturtevant 2012): ``.map`` grids and ``.scen`` problem lists.

``.map``::

    type octile
    height H
    width W
    map
    <H rows of W characters>   '.', 'G', 'S' free; '@', 'O', 'T', 'W' blocked

``.scen`` (version 1): a ``version`` line, then one problem per line, tab-separated: bucket, map
file, width, height, start x, start y, goal x, goal y, the optimal 8-connected length (moves cost 1
and sqrt(2), no corner cutting).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mnhs_taichi.errors import MapError, shown

FREE = frozenset(".GS")
BLOCKED = frozenset("@OTW")


@dataclass(frozen=True)
class Query:
    """One problem: cells (x, y), the published 8-connected optimum (cells), its bucket."""

    bucket: int
    map: str
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float


def tolerance(optimal: float) -> float:
    """How far a correct length may differ from a published one: the older files carry 6
    significant digits (their README)."""
    return max(1e-3, 6e-6 * optimal)


def read_scenarios(path: str | Path) -> list[Query]:
    """The problems of a ``.scen`` file, in file order; :class:`MapError` for a malformed line."""
    path = Path(path)
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        parts = line.split("\t")
        if number == 1 and line.startswith("version") or not line.strip():
            continue
        if len(parts) < 9:
            raise MapError(path, f"line {number}: expected 9 tab-separated fields, got {len(parts)}")
        try:
            rows.append(Query(int(parts[0]), parts[1], (int(parts[4]), int(parts[5])),
                                 (int(parts[6]), int(parts[7])), float(parts[8])))
        except ValueError:
            raise MapError(path, f"line {number}: malformed numbers") from None
    return rows


def parse_map(path: Path) -> np.ndarray:
    """The (H, W) bool free grid of a Moving AI ``.map`` file; :class:`MapError` when malformed."""
    try:
        text = path.read_text(encoding="ascii")
    except UnicodeDecodeError:
        raise MapError(path, "not a Moving AI map (non-ASCII bytes)") from None
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    header: dict[str, str] = {}
    body_start = None
    for number, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0] == "map" and len(words) == 1:
            body_start = number + 1
            break
        if len(words) != 2 or words[0] not in ("type", "height", "width"):
            raise MapError(path, f"malformed .map header at line {number + 1}: {shown(line.strip())}")
        header[words[0]] = words[1]
    missing = [key for key in ("type", "height", "width") if key not in header]
    if body_start is None or missing:
        raise MapError(path, f"malformed .map header: missing {', '.join(missing) or 'the map line'}")
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError:
        raise MapError(path, "malformed .map header: height and width must be integers") from None
    if height <= 0 or width <= 0:
        raise MapError(path, f"zero-size map ({width}x{height})")
    rows = lines[body_start:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise MapError(path, f"malformed .map: header says {height} rows, file has {len(rows)}")
    free = np.zeros((height, width), dtype=bool)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise MapError(path, f"malformed .map row {r + 1}: {len(row)} characters, expected {width}")
        unknown = set(row) - FREE - BLOCKED
        if unknown:
            raise MapError(path, f"malformed .map row {r + 1}: unknown terrain {''.join(sorted(unknown))!r}")
        free[r] = [ch in FREE for ch in row]
    return free
