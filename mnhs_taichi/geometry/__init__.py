"""Exact float64 geometry in pixels: the line-of-sight rule, path length and clearance (``lines``),
polylines sampled by arc length (``polyline``) and homotopy classes (``homotopy``).

The reference that every reported path is checked with lives here; it imports numpy alone.
"""

from mnhs_taichi.geometry.lines import (  # noqa: F401  (the package's names)
    keeps_clearance, path_clearance, path_length, segment_blocked, segments_blocked, validate_path,
)
