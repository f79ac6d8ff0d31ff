"""Taichi start-up: the project's one ``ti.init`` call site, idempotent and lazy.

``arch``: ``cpu`` (default), ``gpu`` (CUDA or Vulkan when present, else the CPU with a visible
warning), ``cuda`` or ``vulkan`` (an error when that backend is not available). Taichi's offline
cache is on, so a second process reuses the compiled kernels instead of compiling them again.
"""

import contextlib
import io
import os
import sys

ARCHES = ("cpu", "gpu", "cuda", "vulkan")

_started: dict[str, str] = {}


class BackendError(RuntimeError):
    """The requested Taichi backend is not available on this machine."""


@contextlib.contextmanager
def _quiet_stdout():
    """Keep Taichi's banner and start-up lines off stdout (the app's own output lives there)."""
    os.environ.setdefault("TI_ENABLE_PYBUF", "0")
    with contextlib.redirect_stdout(io.StringIO()):
        yield


@contextlib.contextmanager
def _quiet_stderr_fd():
    """Taichi's C++ logger writes straight to fd 2 (e.g. "libcuda.so lib not found" while probing)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as sink:
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def init(arch: str = "cpu", *, debug: bool = False) -> str:
    """Start Taichi on ``arch`` once; returns the backend it runs on (``x64``, ``cuda``, ...).

    Calling again with the same ``arch`` does nothing; another ``arch`` restarts Taichi on it.
    """
    if arch not in ARCHES:
        raise ValueError(f"arch must be one of {', '.join(ARCHES)}, got {arch!r}")
    if _started.get("requested") == arch:
        return _started["running"]
    with _quiet_stdout():
        import taichi as ti
    from taichi.lang.misc import is_arch_supported

    wanted = {"cpu": ti.cpu, "gpu": ti.gpu, "cuda": ti.cuda, "vulkan": ti.vulkan}[arch]
    with _quiet_stderr_fd():
        available = {name: is_arch_supported(a) for name, a in (("cuda", ti.cuda), ("vulkan", ti.vulkan))}
    if arch in ("cuda", "vulkan") and not available[arch]:
        raise BackendError(f"arch {arch!r}: no {arch.upper()} device or driver on this machine")
    if arch == "gpu" and not any(available.values()):
        wanted = ti.cpu
    with _quiet_stdout():
        ti.init(arch=wanted, offline_cache=True, debug=debug, log_level=ti.ERROR)
    running = ti.lang.impl.current_cfg().arch.name
    if arch == "gpu" and running in ("x64", "arm64"):
        print("warning: --arch gpu: no GPU backend available, running on the CPU", file=sys.stderr)
    _started.update(requested=arch, running=running)
    return running


def ensure_started() -> str:
    """Start Taichi on the CPU unless it already runs; returns the running backend."""
    return _started["running"] if _started else init("cpu")


def running_arch() -> str | None:
    """The backend Taichi runs on, or None before it starts."""
    return _started.get("running")
