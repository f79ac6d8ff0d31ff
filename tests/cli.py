"""Running app.py as a user would, and the small maps the command-line tests share."""

import os
import subprocess
import sys
import time

import numpy as np
from conftest import PROJECT

APP = PROJECT / "app.py"


def run_app(*args, cwd=PROJECT, env=None, timeout=240) -> subprocess.CompletedProcess:
    """``python app.py ARGS`` to the end (arguments turned into text), Python's warnings off."""
    env = {**(os.environ if env is None else env), "PYTHONWARNINGS": "ignore"}
    return subprocess.run([sys.executable, str(APP), *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


def start_app(*args, cwd=PROJECT, stderr=subprocess.PIPE) -> subprocess.Popen:
    """``python app.py ARGS`` started, stdout (and by default stderr) piped, Python's warnings off."""
    return subprocess.Popen([sys.executable, str(APP), *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=stderr, text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})


def wait_until(probe, what: str, timeout: float = 120.0, every: float = 0.01):
    """Polls ``probe()`` until it returns something other than None or False (a state the test
    waits on: a file, an open pipe), and returns that; fails after ``timeout`` s naming ``what``."""
    deadline = time.monotonic() + timeout
    while (found := probe()) in (None, False):
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(every)
    return found


def start_on_a_terminal(*args):
    """``app.py ARGS`` with stderr on a pseudo-terminal, so its progress shows there: ``(process,
    wait_for)``, where ``wait_for(text)`` reads the terminal until ``text`` appears (a stage marker,
    not a clock), ``wait_for(None)`` to its end."""
    import fcntl
    import pty
    import struct
    import termios

    main, side = pty.openpty()
    fcntl.ioctl(side, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))   # a new pty is 0 columns wide
    run = start_app(*args, stderr=side)
    os.close(side)
    seen = []

    def wait_for(text: str | None, timeout: float = 120.0) -> str:
        """Everything the terminal showed up to ``text`` (None: to the end, once the process is over)."""
        import select

        deadline = time.time() + timeout
        while time.time() < deadline and (text is None or text not in "".join(seen)):
            ready, _, _ = select.select([main], [], [], 0.1)
            if ready:
                try:
                    seen.append(os.read(main, 4096).decode(errors="replace"))
                except OSError:
                    break
        assert text is None or text in "".join(seen), "".join(seen)[-500:]
        return "".join(seen)

    return run, wait_for


def block_image() -> np.ndarray:
    """200 x 240 px, white, with one black 100 x 100 square: a quick map for the command line."""
    image = np.full((200, 240), 255, np.uint8)
    image[50:150, 60:160] = 0
    return image
