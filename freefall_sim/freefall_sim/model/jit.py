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
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

import numba
from numba.core.caching import FunctionCache
from numba.core.runtime import rtsys

F = TypeVar("F", bound=Callable)


def _cache_directory() -> Path:
    """Where compiled kernels of the current model sources are cached."""
    digest = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "freefall-rig" / "numba"
    return Path(base) / digest.hexdigest()[:16]


numba.config.CACHE_DIR = str(_cache_directory())  # type: ignore[attr-defined]  # set at run time, not typed


class _CacheReadWithoutRefresh(FunctionCache):
    """numba's on-disk cache of a kernel, read without first refreshing the compiler's target context.

    numba's ``load_overload`` refreshes it before it reads a cache entry: that imports every lowering module of
    numba (numpy ufuncs, linear algebra, whose BLAS probe imports scipy.linalg, random generators, typed
    containers...), 0.2-0.5 s of CPU in every process that loads the model, and none of it is used to link
    machine code read from the cache. What that code needs is numba's runtime (the reference counting of an
    :func:`allocating_kernel`'s arrays), initialised here as the refresh would. A cache miss compiles as numba
    does: its compiler refreshes the context itself."""

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        rtsys.initialize(target_context)
        return self._load_overload(sig, target_context)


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
    compiled = numba.njit(**options)(function)
    if compiled is not function:  # NUMBA_DISABLE_JIT=1 hands the function back
        compiled._cache = _CacheReadWithoutRefresh(function)
    return cast(F, compiled)
