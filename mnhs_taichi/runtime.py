"""Taichi start-up: the project's one ``ti.init`` call site, idempotent and lazy.

``arch``: ``cpu`` (default), ``gpu`` (CUDA or Vulkan when present, else the CPU with a visible
warning), ``cuda`` or ``vulkan`` (an error when that backend is not available). Taichi's offline
cache is on, so a second process reuses the compiled kernels instead of compiling them again.
"""

import contextlib
import io
import os
import warnings

from mnhs_taichi.stdio import silenced_stderr

ARCHES = ("cpu", "gpu", "cuda", "vulkan")

_started: dict[str, str] = {}


class BackendError(RuntimeError):
    """The requested Taichi backend is not available on this machine."""


@contextlib.contextmanager
def _quiet_stdout():
    """Keep Taichi's banner and start-up lines off stdout (the app's own output lives there).

    While stdout is redirected, Taichi's import would take this for a notebook and wrap every kernel
    call to flush a print buffer; TI_ENABLE_PYBUF=0 says otherwise, for the import alone."""
    saved = os.environ.get("TI_ENABLE_PYBUF")
    os.environ["TI_ENABLE_PYBUF"] = "0"
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        if saved is None:
            os.environ.pop("TI_ENABLE_PYBUF", None)
        else:
            os.environ["TI_ENABLE_PYBUF"] = saved


def init(arch: str = "cpu", *, debug: bool = False) -> str:
    """Start Taichi on ``arch`` once; returns the backend it runs on (``x64``, ``cuda``, ...).

    Calling again with the same ``arch`` and ``debug`` does nothing; anything else restarts Taichi.
    """
    if arch not in ARCHES:
        raise ValueError(f"arch must be one of {', '.join(ARCHES)}, got {arch!r}")
    if _started.get("requested") == (arch, debug):
        return _started["running"]
    with _quiet_stdout():
        import taichi as ti
    from taichi.lang.misc import is_arch_supported

    wanted = {"cpu": ti.cpu, "gpu": ti.gpu, "cuda": ti.cuda, "vulkan": ti.vulkan}[arch]
    with silenced_stderr():
        available = {name: is_arch_supported(a) for name, a in (("cuda", ti.cuda), ("vulkan", ti.vulkan))}
    if arch in ("cuda", "vulkan") and not available[arch]:
        raise BackendError(f"arch {arch!r}: no {arch.upper()} device or driver on this machine")
    if arch == "gpu" and not any(available.values()):
        wanted = ti.cpu
    with _quiet_stdout():
        ti.init(arch=wanted, offline_cache=True, debug=debug, log_level=ti.ERROR)
    running = ti.lang.impl.current_cfg().arch.name
    if arch == "gpu" and running in ("x64", "arm64"):
        warnings.warn("arch gpu: no GPU backend available, running on the CPU", RuntimeWarning, stacklevel=2)
    _started.update(requested=(arch, debug), running=running)
    return running


def ensure_started() -> str:
    """Start Taichi on the CPU unless it already runs; returns the running backend."""
    return _started["running"] if _started else init("cpu")

