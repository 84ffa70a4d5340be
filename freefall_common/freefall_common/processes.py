"""Child processes that end with the process that started them (no ROS)."""

from __future__ import annotations

import ctypes
import signal
import sys

PR_SET_PDEATHSIG = 1  # Linux prctl option: a signal the kernel sends the calling process when its parent ends


def end_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent ends, however that ends (SIGTERM, SIGKILL, a crash):
    Linux's prctl PR_SET_PDEATHSIG; elsewhere nothing. The parent is the *thread* that started this process: the
    signal comes when that thread ends, so start children from a thread that outlives them. Call it first thing in
    the child (before exec, or in a worker's initializer)."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
