"""Keeping C and C++ libraries' own messages off the terminal (they write to fd 2, not sys.stderr)."""

import contextlib
import os
import sys


@contextlib.contextmanager
def stderr_to(target):
    """Point fd 2 at the open file ``target`` for the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        os.dup2(target.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


@contextlib.contextmanager
def silenced_stderr():
    """Send fd 2 to /dev/null for the block: libpng's "libpng error: ..." and Taichi's backend probe
    say in their own words what the caller then reports in one line."""
    with open(os.devnull, "w") as sink, stderr_to(sink):
        yield
