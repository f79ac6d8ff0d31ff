"""Running app.py as a user would, and the small maps the command-line tests share."""

import os
import subprocess
import sys

import numpy as np
from conftest import PROJECT

APP = PROJECT / "app.py"


def run_app(*args, cwd=PROJECT, env=None, timeout=240) -> subprocess.CompletedProcess:
    """``python app.py ARGS`` to the end (arguments turned into text), Python's warnings off."""
    env = {**(os.environ if env is None else env), "PYTHONWARNINGS": "ignore"}
    return subprocess.run([sys.executable, str(APP), *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


def block_image() -> np.ndarray:
    """200 x 240 px, white, with one black 100 x 100 square: a quick map for the command line."""
    image = np.full((200, 240), 255, np.uint8)
    image[50:150, 60:160] = 0
    return image
