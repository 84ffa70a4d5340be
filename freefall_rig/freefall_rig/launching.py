"""Running rig nodes without a launch system.

- :func:`node_executable`: where a package's installed executable is, as ``ros2 run`` finds it.
- :func:`lease_domain`: a ``ROS_DOMAIN_ID`` no other run on this machine holds (a file lock per id), so
  parallel test runs and rigs never cross-talk.
- :class:`NodeProcess`: a node as a subprocess in its own process group, killed with its parent if the parent
  dies, and always stopped (SIGINT, then SIGKILL) by :meth:`NodeProcess.stop`.
- :class:`InProcessNode`: nodes in this process, in their own rclpy context on a leased domain, spun by their
  own executor thread.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import select
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING

from freefall_common.names import MAX_DOMAIN_ID
from freefall_common.processes import ends_with_this_process

if TYPE_CHECKING:
    from rclpy.node import Node

# ROS 2 advises domain ids 0..101 on Linux (higher ids collide with ephemeral ports). 73 is the rig's default
# (setup/env.sh) for interactive use; leased ids avoid it.
LEASABLE_DOMAINS: tuple[int, ...] = tuple(d for d in range(1, 102) if d != 73)
LOCK_DIR = Path(tempfile.gettempdir()) / "freefall-ros-domains"


def node_executable(package: str, executable: str) -> str:
    """Path of ``executable`` of an installed ament package (``<prefix>/lib/<package>/<executable>``, what
    ``ros2 run package executable`` starts); FileNotFoundError naming it when the package is not built."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        path = Path(get_package_prefix(package)) / "lib" / package / executable
    except PackageNotFoundError:
        raise FileNotFoundError(f"package {package} is not installed (run setup/setup.sh)") from None
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path}: {package} has no executable {executable} (run setup/setup.sh)")
    return str(path)


class DomainLease:
    """A ROS domain id held exclusively (by an advisory file lock) until :meth:`release`."""

    def __init__(self, domain_id: int, lock_file: IO[bytes]) -> None:
        self.domain_id = domain_id
        self._lock_file: IO[bytes] | None = lock_file

    def release(self) -> None:
        """Give the domain id back (idempotent)."""
        if self._lock_file is not None:
            self._lock_file.close()  # closing drops the flock
            self._lock_file = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


class DomainBusy(RuntimeError):
    """The domain id asked for is held by another rig on this machine (or every leasable one is)."""


def lease_domain(domain_id: int | None = None) -> DomainLease:
    """Lease ``domain_id`` (0..232), or any free leasable id when None; DomainBusy when it is held."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    if domain_id is not None and not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise ValueError(f"ROS domain id {domain_id}: allowed 0..{MAX_DOMAIN_ID}")
    candidates = [domain_id] if domain_id is not None else random.sample(LEASABLE_DOMAINS, len(LEASABLE_DOMAINS))
    for candidate in candidates:
        lock_file = open(LOCK_DIR / f"{candidate}.lock", "wb")  # noqa: SIM115 - held by the lease
        try:
            fcntl.flock(lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock_file.close()
            continue
        return DomainLease(candidate, lock_file)
    if domain_id is not None:
        raise DomainBusy(f"ROS domain {domain_id} is held by another rig on this machine")
    raise DomainBusy(f"all {len(candidates)} leasable ROS domain ids are in use on this machine")


class NodeProcess:
    """A node (or any command) run as a subprocess on a given ROS domain.

    The child gets its own process group (so a stop reaches everything it started) and dies with its parent
    (so nothing outlives a crashed test). Output goes to ``log_path``. Start it from a long-lived thread:
    the parent-death signal fires when the starting thread ends.
    """

    def __init__(
        self,
        argv: Sequence[str],
        *,
        domain_id: int,
        log_path: Path,
        env: dict[str, str] | None = None,
    ) -> None:
        self.argv = list(argv)
        self.domain_id = domain_id
        self.log_path = Path(log_path)
        self._env = {**os.environ, **(env or {}), "ROS_DOMAIN_ID": str(domain_id)}
        self._proc: subprocess.Popen[bytes] | None = None

    def start(self) -> NodeProcess:
        """Start the process; returns self."""
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.log_path, "ab") as log:
            self._proc = subprocess.Popen(
                self.argv,
                env=self._env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
                preexec_fn=ends_with_this_process(),
            )
        return self

    @property
    def pid(self) -> int:
        """Process id (the process group id too)."""
        assert self._proc is not None, "not started"
        return self._proc.pid

    def is_running(self) -> bool:
        """True while the process has not exited."""
        return self._proc is not None and self._proc.poll() is None

    @property
    def returncode(self) -> int | None:
        """Exit status once it has exited (negative: killed by that signal)."""
        return None if self._proc is None else self._proc.poll()

    def send_signal(self, sig: int) -> None:
        """Send a signal to the whole process group."""
        if self.is_running():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.pid, sig)

    def stop(self, timeout: float = 5.0) -> int | None:
        """Stop it: SIGINT to the group, then SIGKILL after ``timeout`` s. Idempotent; returns the status."""
        if self._proc is None:
            return None
        if self._proc.poll() is None:
            self.send_signal(signal.SIGINT)
            self._wait_for_exit(timeout)
        # Whatever happened to the leader, nothing of the group may survive.
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self._proc.pid, signal.SIGKILL)
        self._proc.wait()
        return self._proc.returncode

    def _wait_for_exit(self, timeout: float) -> None:
        """Wait until the process exits or ``timeout`` s pass, woken by the exit itself (a pidfd becomes readable).
        Popen.wait(timeout) polls instead, every 50 ms once it has waited 64 ms: stopping a rig's two nodes waited
        up to 0.1 s more than they took."""
        assert self._proc is not None
        try:
            pidfd = os.pidfd_open(self._proc.pid)  # Linux >= 5.3; a process that exited and awaits reaping too
        except OSError:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self._proc.wait(timeout)
            return
        try:
            select.select([pidfd], [], [], timeout)
        finally:
            os.close(pidfd)

    def log_text(self) -> str:
        """What the process printed so far."""
        try:
            return self.log_path.read_text(errors="replace")
        except FileNotFoundError:
            return ""

    def __enter__(self) -> NodeProcess:
        return self.start() if self._proc is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class InProcessNode:
    """Nodes built by ``factory(context)`` in a private rclpy context, spun by an executor thread.

    ``factory`` returns one node or a sequence of nodes, all created with ``context=context``.
    """

    def __init__(self, factory: Callable[..., object], *, domain_id: int) -> None:
        self._factory = factory
        self.domain_id = domain_id
        self.context = None
        self.nodes: list = []
        self._executor = None
        self._thread: threading.Thread | None = None
        self._spinning = threading.Event()

    def start(self) -> InProcessNode:
        """Create the context, the nodes and the executor thread; returns self."""
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
        try:
            made = self._factory(self.context)
            self.nodes = list(made) if isinstance(made, (list, tuple)) else [made]
            self._executor = SingleThreadedExecutor(context=self.context)
            for node in self.nodes:
                self._executor.add_node(node)
        except BaseException:
            self.stop()
            raise
        self._spinning.set()
        self._thread = threading.Thread(target=self._spin, name="freefall-inprocess-executor", daemon=True)
        self._thread.start()
        return self

    def _spin(self) -> None:
        from freefall_common.ros import spin_while

        spin_while(self._executor, self._spinning)

    @property
    def node(self) -> Node:
        """The first (usually only) node."""
        return self.nodes[0]

    def stop(self) -> None:
        """Stop the executor thread, destroy the nodes, shut the context down (idempotent)."""
        self._spinning.clear()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self._executor is not None:
            self._executor.shutdown(timeout_sec=2.0)
        for node in self.nodes:
            with contextlib.suppress(Exception):
                node.destroy_node()
        if self.context is not None:
            self.context.try_shutdown()
        self.nodes = []
        self._executor = None
        self.context = None

    def __enter__(self) -> InProcessNode:
        return self.start() if self.context is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def wait_for(predicate: Callable[[], bool], timeout: float, interval: float = 0.01) -> bool:
    """Poll ``predicate`` until true or ``timeout`` s (wall clock) pass; returns its last value."""
    deadline = time.monotonic() + timeout
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(interval)
