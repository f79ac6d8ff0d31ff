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
        handle, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(f"{flag} {path}: cannot write in {path.parent}: {error.strerror}") from None
    return path


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` (text is UTF-8) to ``path`` whole, then move it into place; returns the path."""
    path = Path(path)
    handle, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(content.encode() if isinstance(content, str) else content)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise
    return path
