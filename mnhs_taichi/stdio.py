"""Keeping C and C++ libraries' own messages off the terminal (they write to fd 2, not sys.stderr)."""

import contextlib
import os
import sys


@contextlib.contextmanager
def silenced_stderr():
    """Send fd 2 to /dev/null for the block: libpng's "libpng error: ..." and Taichi's backend probe
    say in their own words what the caller then reports in one line."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as sink:
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
