"""Child processes that end with the process that started them (no ROS)."""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import sys
from collections.abc import Callable

PR_SET_PDEATHSIG = 1  # Linux prctl option: a signal the kernel sends the calling process when its parent ends


def end_with(parent: int) -> None:
    """In a child of ``parent`` (pid), first thing (before exec, or in a worker's initializer): ask the kernel to
    SIGKILL this process when its parent ends, however that ends (SIGTERM, SIGKILL, a crash): Linux's prctl
    PR_SET_PDEATHSIG; elsewhere nothing. A parent that ended before the request gets no signal sent: the child
    then ends at once. The parent is the *thread* that started this process: the signal comes when that thread
    ends, so start children from a thread that outlives them."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:
        os._exit(1)


def ends_with_this_process() -> Callable[[], None]:
    """A ``preexec_fn`` for :class:`subprocess.Popen`: the child ends with this process (:func:`end_with`)."""
    return functools.partial(end_with, os.getpid())
