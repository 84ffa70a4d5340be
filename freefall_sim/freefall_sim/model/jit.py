"""Compilation of the model's element laws and integrator with numba (no ROS, no scipy).

Every element keeps its law in one function decorated with :func:`kernel`; the element's Python method and the
compiled right-hand side of the whole rig call that same function, so each equation is written once.

Compiled code is cached on disk under ``NUMBA_CACHE_DIR`` (setup/env.sh puts it in the project's ``.cache``;
otherwise ``~/.cache/freefall-rig/numba``), in a directory named after a hash of every model source file:
numba checks only a function's own file before reusing its cache, and a kernel inlines kernels of other files,
so a change to any model file must start a new cache. ``NUMBA_DISABLE_JIT=1`` runs the very same functions as
plain Python (slow, for debugging).
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable)


def _cache_directory() -> Path:
    """Where compiled kernels of the current model sources are cached."""
    digest = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "freefall-rig" / "numba"
    return Path(base) / digest.hexdigest()[:16]


numba.config.CACHE_DIR = str(_cache_directory())  # type: ignore[attr-defined]  # set at run time, not typed


def _answer_numbas_blas_probe() -> None:
    """numba's numpy support (``numba.np.arraymath``) probes for a BLAS when the first kernel loads, by importing
    scipy.linalg: 0.2-0.5 s of CPU in every process that runs the model, for np.vdot and np.inner, which no
    kernel calls. That probe is answered "none" (those two would run as plain loops); every other use of a BLAS
    (np.dot, np.linalg) still looks for scipy when it is compiled, as numba does."""
    if "numba.np.arraymath" in sys.modules:  # loaded already: its probe has run
        return
    from numba.np import linalg

    look_for_blas = linalg.ensure_blas

    def ensure_blas() -> None:
        if sys._getframe(1).f_globals.get("__name__") == "numba.np.arraymath":
            raise ImportError("no BLAS probe: no kernel calls np.vdot or np.inner")
        look_for_blas()

    linalg.ensure_blas = ensure_blas


_answer_numbas_blas_probe()


def kernel(function: F) -> F:
    """Compile ``function`` in nopython mode: IEEE arithmetic (no fastmath) as in plain Python, except that a
    division by zero gives inf or nan, as numpy's does, where Python raises (the integrator rejects a step whose
    right-hand side is not finite).

    A kernel creates no array (it reads and writes those it is given, views included) and is compiled without
    numba's runtime: with it, every compiled function counts a reference on each array it receives, an atomic
    increment and decrement per array and call, which took a sixth of a nominal extension's time. An array
    created in a kernel fails to compile (no implementation of ``empty``...): use :func:`allocating_kernel`."""
    return _compile(function, runtime=False)


def allocating_kernel(function: F) -> F:
    """:func:`kernel` for a function that creates arrays (numpy calls, copies, array arithmetic): compiled with
    numba's runtime, which owns them and counts their references."""
    return _compile(function, runtime=True)


def _compile(function: F, runtime: bool) -> F:
    # ``_nrt`` is numba's own switch for its runtime (a target option its typing stubs do not list).
    options: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "_nrt": runtime}
    return cast(F, numba.njit(**options)(function))
