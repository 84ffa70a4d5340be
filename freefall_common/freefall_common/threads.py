"""The rig's threads named at the OS level, so that ``top -H``, ``ps -L``, ``perf`` and a profiler's native view
tell them apart (Python 3.11 leaves every thread of a node named after the process), and ``freefall bench``
can say which thread of a node the CPU went to."""

from __future__ import annotations

import ctypes
import sys
import threading

PR_SET_NAME = 15  # Linux prctl option: the calling thread's name
OS_NAME_BYTES = 15  # Linux keeps this many bytes of a thread's name
PREFIXES = ("freefall-", "freefall_")  # every rig thread's Python name starts so; the OS name has no room for it


def os_thread_name(name: str) -> str:
    """The OS name of a rig thread named ``name`` in Python: without the rig's prefix, cut to the bytes Linux
    keeps (``freefall-sim-stepper`` -> ``sim-stepper``)."""
    for prefix in PREFIXES:
        name = name.removeprefix(prefix)
    return name.encode()[:OS_NAME_BYTES].decode(errors="ignore")


class NamedThread(threading.Thread):
    """A thread that bears its name (:func:`os_thread_name`) at the OS level too, on Linux."""

    def run(self) -> None:
        if sys.platform == "linux":
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_NAME, ctypes.c_char_p(os_thread_name(self.name).encode()), 0, 0, 0)
        super().run()
