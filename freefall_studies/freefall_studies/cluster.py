"""A Dask cluster of separate processes on loopback, started with the ``dask`` command as the README says.

For the tests and benchmarks that must show a sweep on a real cluster (a scheduler and worker processes talking
TCP), not an in-process one.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from freefall_common.processes import ends_with_this_process

START_TIMEOUT = 60.0  # s for the scheduler to write its address and the workers to join


def dask_command() -> str:
    """The ``dask`` command of this environment (the one whose Python has the rig's packages)."""
    found = shutil.which("dask", path=str(Path(sys.executable).parent))
    if found is None:
        raise RuntimeError(f"no dask command beside {sys.executable}: run setup/setup.sh")
    return found


@contextlib.contextmanager
def loopback_cluster(workers: int) -> Iterator[str]:
    """A scheduler and ``workers`` single-threaded worker processes on 127.0.0.1; yields the scheduler's
    address (tcp://127.0.0.1:port) once every worker has joined, and stops them all after the block."""
    from dask.distributed import Client

    dask = dask_command()
    with tempfile.TemporaryDirectory(prefix="freefall-dask-") as work:
        address_file = Path(work) / "scheduler.json"
        # the scheduler's and the workers' scratch go with the cluster (by default a dask-scratch-space in /tmp,
        # left there for good)
        env = {**os.environ, "DASK_TEMPORARY_DIRECTORY": work}
        started = [
            subprocess.Popen(
                [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"]
                + ["--scheduler-file", str(address_file)],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                preexec_fn=ends_with_this_process(),
            )
        ]
        try:
            deadline = time.monotonic() + START_TIMEOUT
            while not address_file.exists():
                if time.monotonic() > deadline or started[0].poll() is not None:
                    raise RuntimeError("the Dask scheduler did not start")
                time.sleep(0.1)
            address = str(json.loads(address_file.read_text())["address"])
            started.append(
                subprocess.Popen(
                    [dask, "worker", address, "--nworkers", str(workers), "--nthreads", "1"]
                    + ["--no-dashboard", "--host", "127.0.0.1", "--preload", "freefall_studies.worker"],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    preexec_fn=ends_with_this_process(),
                )
            )
            with Client(address) as client:
                client.wait_for_workers(workers, timeout=START_TIMEOUT)
            yield address
        finally:
            for process in reversed(started):
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
