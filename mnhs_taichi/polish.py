"""The refinement's last step behind one seam, as ``sight.py`` is line of sight's: the engine's
``Planner(..., polish=exact_band)`` asks it, and the exact planner answers (``exact/polish.py``: the
exact optimum within ``width`` px of the refined path), imported only when a run gets there."""


def exact_band(problem, path, accept, width: float, should_stop=None):
    """``exact.polish.band_polish``: ``path``, or the shorter exact optimum in the band round it."""
    from mnhs_taichi.exact.polish import band_polish

    return band_polish(problem, path, accept, width, should_stop)
