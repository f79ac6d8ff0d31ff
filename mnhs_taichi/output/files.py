"""Writing a file so that a reader never sees half of it: the content goes to a temporary file in
the target's folder, which then replaces the target in one step (an older good file survives a
failed write, and of concurrent writers the last to finish wins whole)."""

import os
import tempfile
from pathlib import Path


class OutputError(ValueError):
    """An output file the run could not write; the message is one line naming the flag and file."""


def check_target(flag: str, path: str | Path, suffixes: tuple[str, ...], what: str) -> Path:
    """Refuse, before any work, an output file the run could not write: the wrong suffix, a folder,
    a folder that does not exist or cannot take the temporary file it is written through."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise OutputError(f"{flag} {path}: {what} must end in {' or '.join(suffixes)}")
    if path.exists() and not path.is_file():
        raise OutputError(f"{flag} {path}: exists and is not a file")
    if not path.parent.is_dir():
        raise OutputError(f"{flag} {path}: folder {path.parent} does not exist")
    try:   # the folder must take the temporary file the output is written through
        handle, probe = temporary_beside(path)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(f"{flag} {path}: cannot write in {path.parent}: {error.strerror}") from None
    return path


def temporary_beside(path: Path) -> tuple[int, str]:
    """``(handle, name)`` of a new temporary file in ``path``'s folder, named after it, with the
    permissions the umask gives a new file (``mkstemp`` alone makes it 0600, so the file moved into
    place could not be read by another account, a ROS node's say)."""
    handle, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    mask = os.umask(0)
    os.umask(mask)
    os.fchmod(handle, 0o666 & ~mask)
    return handle, temp


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` (text is UTF-8) to ``path`` whole, then move it into place; returns the path."""
    path = Path(path)
    handle, temp = temporary_beside(path)
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(content.encode() if isinstance(content, str) else content)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise
    return path
