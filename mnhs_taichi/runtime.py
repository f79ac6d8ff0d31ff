"""Taichi start-up: the project's one ``ti.init`` call site, idempotent and lazy.

``arch``: ``cpu`` (default), ``gpu`` (CUDA, or Vulkan on a real GPU, else the CPU with a
warning), ``cuda`` or ``vulkan`` (an error when that backend is not available). A software
rasteriser behind Vulkan (Mesa's llvmpipe/lavapipe, SwiftShader) is not a GPU: ``gpu`` then falls
back to the CPU, and ``vulkan`` runs on it but says so ("vulkan (software: llvmpipe ...)"). The
device's name is read from Taichi's own start-up log. Taichi's offline cache is on, so a second
process reuses the compiled kernels instead of compiling them again.
"""

import contextlib
import io
import os
import re
import tempfile
import warnings

from mnhs_taichi.stdio import silenced_stderr, stderr_to

ARCHES = ("cpu", "gpu", "cuda", "vulkan")
CPU_BACKENDS = ("x64", "arm64")   # what Taichi calls its CPU backend, by machine

_started: dict[str, str] = {}


class BackendError(RuntimeError):
    """The requested Taichi backend is not available on this machine."""


class BackendWarning(RuntimeWarning):
    """The requested backend is not what runs (``gpu`` fell back to the CPU)."""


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


SOFTWARE_RASTERISERS = ("llvmpipe", "lavapipe", "softpipe", "swiftshader")


def is_software(device: str) -> bool:
    """Is the Vulkan device ``device`` (its name) a CPU rasteriser rather than a GPU?"""
    name = device.lower()
    return any(word in name for word in SOFTWARE_RASTERISERS)


def _vulkan_device(ti) -> str:
    """The name of the Vulkan device Taichi picks, from its trace log (Taichi is reset after)."""
    with tempfile.TemporaryFile() as log:
        with _quiet_stdout(), stderr_to(log):
            ti.init(arch=ti.vulkan, offline_cache=True, log_level=ti.TRACE)
            ti.reset()
            ti.set_logging_level(ti.ERROR)
        log.seek(0)
        found = re.search(r'Vulkan Device "([^"]+)"', log.read().decode(errors="replace"))
    return found.group(1) if found else "unknown device"


def init(arch: str = "cpu", *, debug: bool = False, threads: int | None = None) -> str:
    """Start Taichi on ``arch`` once; returns the backend it runs on (``x64``, ``cuda``, ``vulkan``,
    or ``vulkan (software: <device>)``).

    ``threads``: the CPU backend's thread count (None: Taichi's default, every core); a study's
    workers run one each. Calling again with the same arguments does nothing; anything else
    restarts Taichi.
    A fallback from ``gpu`` to the CPU is a :class:`BackendWarning`.
    """
    if arch not in ARCHES:
        raise ValueError(f"arch must be one of {', '.join(ARCHES)}, got {arch!r}")
    if _started.get("requested") == (arch, debug, threads):
        return _started["running"]
    with _quiet_stdout():
        import taichi as ti
    from taichi.lang.misc import is_arch_supported

    with silenced_stderr():
        available = {name: is_arch_supported(a) for name, a in (("cuda", ti.cuda), ("vulkan", ti.vulkan))}
    if arch in ("cuda", "vulkan") and not available[arch]:
        raise BackendError(f"arch {arch!r}: no {arch.upper()} device or driver on this machine")
    wanted, device, fallback = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan}.get(arch), None, None
    if arch == "gpu":
        wanted = ti.cuda if available["cuda"] else ti.vulkan if available["vulkan"] else ti.cpu
        if not any(available.values()):
            fallback = "no GPU backend available"
    if wanted == ti.vulkan:
        device = _vulkan_device(ti)
        if arch == "gpu" and is_software(device):
            wanted, fallback = ti.cpu, f"the only Vulkan device is a software rasteriser ({device})"
    with _quiet_stdout():
        extra = {} if threads is None else {"cpu_max_num_threads": threads}
        ti.init(arch=wanted, offline_cache=True, debug=debug, log_level=ti.ERROR, **extra)
    running = ti.lang.impl.current_cfg().arch.name
    if running == "vulkan" and device is not None and is_software(device):
        running = f"vulkan (software: {device})"
    if fallback:
        warnings.warn(f"arch gpu: {fallback}, running on the CPU", BackendWarning, stacklevel=2)
    _started.clear()
    _started.update(requested=(arch, debug, threads), running=running)
    return running


def ensure_started() -> str:
    """Start Taichi on the CPU unless it already runs; returns the running backend."""
    return _started["running"] if _started else init("cpu")



def on_cpu() -> bool:
    """Does Taichi run (start, if it has not) on the CPU backend?"""
    return ensure_started() in CPU_BACKENDS


def supports_int64() -> bool:
    """Does the running backend take 64-bit integers in kernels? (Vulkan devices without
    ``shaderInt64`` refuse them; Taichi has no query for it, so a two-line kernel is tried, once.)"""
    running = ensure_started()
    if "int64" not in _started:
        if on_cpu() or running == "cuda":
            _started["int64"] = True
        else:
            import numpy as np
            import taichi as ti

            @ti.kernel
            def probe(out: ti.types.ndarray(dtype=ti.i64, ndim=1)):
                out[0] = ti.cast(1, ti.i64) << 40

            out = np.zeros(1, dtype=np.int64)
            try:
                with silenced_stderr():
                    probe(out)
                _started["int64"] = bool(out[0] == 1 << 40)
            except Exception:  # noqa: BLE001  (Taichi's own error for a device that cannot)
                _started["int64"] = False
    return _started["int64"]
