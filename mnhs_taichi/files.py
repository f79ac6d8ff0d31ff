"""Writing a file so that a reader never sees half of it: the content goes to a temporary file in
the target's folder, which then replaces the target in one step (an older good file survives a
failed write, and of concurrent writers the last to finish wins whole)."""

import os
import tempfile
from pathlib import Path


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
