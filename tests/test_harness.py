"""The launch-free test harness: private domains, in-process and subprocess nodes, guaranteed teardown,
and DDS confined to loopback."""

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import psutil
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

from freefall_rig.launching import DomainBusy, lease_domain, wait_for
from freefall_rig.loopback import non_loopback_sockets

ECHO_NODE = Path(__file__).parent / "nodes" / "echo_node.py"
LIFECYCLE_NODE = Path(__file__).parent / "nodes" / "lifecycle_node.py"


def ping_until_pong(domain_id: int, timeout: float = 15.0) -> str:
    """From a fresh participant on ``domain_id``: publish pings until a pong comes back; returns it."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("pinger", context=ctx)
        got: list[str] = []
        node.create_subscription(String, "/test/pong", lambda m: got.append(m.data), 10)
        ping = node.create_publisher(String, "/test/ping", 10)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while not got and time.monotonic() < deadline:
            ping.publish(String(data=f"ping {domain_id}"))
            executor.spin_once(timeout_sec=0.05)
        assert got, f"no pong on domain {domain_id} within {timeout} s"
        return got[0]
    finally:
        ctx.try_shutdown()


def test_a_spin_with_a_wake_interval_runs_callbacks_no_closer_than_it(ros_domain):
    """A 1 kHz timer stands for /clock in fast mode: spun freely it runs hundreds of times a second (~100 on a
    busy machine); with a wake interval, each spin (one callback) starts at least that long after the one before.
    The spins' starts are timed, not the callbacks': a callback starts some way into its spin, by more than 10 ms
    on a machine loaded by the suite and two CPU hogs."""
    from freefall_common.ros import spin_while

    class TimedExecutor(SingleThreadedExecutor):
        def __init__(self, **kwargs) -> None:
            super().__init__(**kwargs)
            self.spins: list[float] = []

        def spin_once(self, timeout_sec: float | None = None) -> None:
            self.spins.append(time.monotonic())
            super().spin_once(timeout_sec)

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("spinner", context=context)
        calls: list[float] = []
        node.create_timer(0.001, lambda: calls.append(time.monotonic()))
        executor = TimedExecutor(context=context)
        executor.add_node(node)
        counted = {}
        interval, spun = 0.05, 1.0  # s
        for wake_interval in (0.0, interval):
            calls.clear()
            executor.spins.clear()
            running = threading.Event()
            running.set()
            threading.Timer(spun, running.clear).start()
            spin_while(executor, running, 0.05, wake_interval)
            counted[wake_interval] = len(calls)
        gaps = [b - a for a, b in zip(executor.spins, executor.spins[1:])]
        assert min(gaps) >= 0.8 * interval  # from one spin's start to the next one's
        assert counted[interval] <= spun / interval + 1 < 2 * (spun / interval + 1) < counted[0.0], counted
    finally:
        context.try_shutdown()


def test_a_node_process_waiting_in_its_spin_stops_at_once_on_a_signal(node_process):
    """Its executor waits an hour between spins (the script sets it): the signal's stop request wakes the spin,
    and the process ends cleanly well within the 5 s NodeProcess.stop allows before SIGKILL. It skips the
    interpreter's teardown, but what the node printed and logged as it was destroyed is in its log: its output to
    the log file block-buffered (as it is wherever PYTHONUNBUFFERED is not set), rcutils' log lines to stdout too."""
    block_buffered = {"PYTHONUNBUFFERED": "", "RCUTILS_LOGGING_USE_STDOUT": "1", "RCUTILS_LOGGING_BUFFERED_STREAM": "1"}
    proc = node_process([sys.executable, str(LIFECYCLE_NODE), "idle"], name="idle", env=block_buffered)
    assert wait_for(lambda: "spinning" in proc.log_text(), 30), proc.log_text()
    time.sleep(0.2)  # the executor is back in its wait
    assert proc.stop() == 0, proc.log_text()
    assert "Traceback" not in proc.log_text()
    assert "[lifecycle_idle]: destroying" in proc.log_text(), proc.log_text()
    assert proc.log_text().rstrip().endswith("destroyed"), proc.log_text()


def test_a_failing_callback_ends_the_node_process_with_its_traceback(node_process):
    proc = node_process([sys.executable, str(LIFECYCLE_NODE), "raise"], name="raise")
    assert wait_for(lambda: not proc.is_running(), 30), proc.log_text()
    assert proc.stop() == 1
    assert "ValueError: boom" in proc.log_text()


def test_a_monitor_whose_intake_failed_stops_and_says_why(node_process, ros_domain, tmp_path):
    """The intake's thread fails on the first message; the executor raises it and the process ends (it does not
    go on with a dead intake, judging nothing). Heartbeats keep coming meanwhile: the stopping monitor does not
    hand what waits in its readers to the handler that failed (it did, which raised again and hid the first
    failure)."""
    from freefall_common import names
    from freefall_interfaces.msg import SimHeartbeat

    proc = node_process(
        [sys.executable, str(LIFECYCLE_NODE), "monitor", "--ros-args", "-p", f"bag_dir:={tmp_path}"], name="monitor"
    )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    try:
        talker = rclpy.create_node("heartbeat_talker", context=context)
        publisher = talker.create_publisher(SimHeartbeat, names.HEARTBEAT, 10)
        assert wait_for(lambda: publisher.get_subscription_count() > 0 or not proc.is_running(), 30)

        def stopped() -> bool:
            for _ in range(20):
                publisher.publish(SimHeartbeat())
            return not proc.is_running()

        assert wait_for(stopped, 30, interval=0.002), proc.log_text()
    finally:
        context.try_shutdown()
    assert proc.stop() == 1
    log = proc.log_text()
    assert "the reader thread freefall-intake failed" in log and "ValueError: cannot handle" in log, log


def test_leased_domains_are_exclusive_and_reusable():
    with lease_domain() as a, lease_domain() as b:
        assert a.domain_id != b.domain_id
        held = a.domain_id
        with pytest.raises(DomainBusy, match=str(held)):
            lease_domain(held)  # exclusive while held
    with lease_domain(held) as again:  # released: the same id can be leased again
        assert again.domain_id == held
    leases = [lease_domain() for _ in range(20)]
    try:
        assert len({lease.domain_id for lease in leases}) == 20
    finally:
        for lease in leases:
            lease.release()


def test_fixture_sets_the_domain_for_the_test(ros_domain):
    assert os.environ["ROS_DOMAIN_ID"] == str(ros_domain)
    assert ros_domain != 73  # never the interactive default


def test_in_process_node_answers(in_process, ros_domain):
    sys.path.insert(0, str(ECHO_NODE.parent))
    try:
        from echo_node import Echo
    finally:
        sys.path.pop(0)
    handle = in_process(lambda ctx: Echo(context=ctx))
    assert ping_until_pong(ros_domain) == f"ping {ros_domain}"
    handle.stop()
    assert handle.context is None


def test_subprocess_node_answers_and_is_stopped(node_process, ros_domain):
    proc = node_process([sys.executable, str(ECHO_NODE)], name="echo")
    assert ping_until_pong(ros_domain) == f"ping {ros_domain}"
    assert proc.is_running()
    status = proc.stop()
    assert not proc.is_running()
    assert not psutil.pid_exists(proc.pid) or psutil.Process(proc.pid).status() == psutil.STATUS_ZOMBIE
    assert status is not None


@pytest.mark.parametrize(
    ("on_sigint", "status"),
    [
        ("time.sleep(0.5)\n    sys.exit(3)", 3),  # slow to end: stop waits for its exit and its status
        ("pass", -signal.SIGKILL),  # deaf to SIGINT: killed once the stop's timeout has passed
    ],
    ids=["slow_to_end", "deaf_to_sigint"],
)
def test_stop_waits_for_the_process_to_end_and_kills_it_after_the_timeout(node_process, on_sigint, status):
    code = (
        "import signal, sys, time\n"
        f"def on_sigint(*_):\n    {on_sigint}\n"
        "signal.signal(signal.SIGINT, on_sigint)\n"
        "print('ready', flush=True)\n"
        "while True: time.sleep(0.01)\n"
    )
    proc = node_process([sys.executable, "-c", code], name="stopped")
    assert wait_for(lambda: "ready" in proc.log_text(), 30), proc.log_text()
    assert proc.stop(timeout=2.0) == status
    assert not proc.is_running()


def test_nodes_on_different_domains_do_not_talk(node_process, ros_domain):
    node_process([sys.executable, str(ECHO_NODE)], name="echo")
    with lease_domain() as other, pytest.raises(AssertionError, match="no pong"):
        ping_until_pong(other.domain_id, timeout=3.0)


def test_no_socket_leaves_loopback(node_process, ros_domain):
    """Every socket of this test process and of its node subprocess is bound to a loopback address."""
    proc = node_process([sys.executable, str(ECHO_NODE)], name="echo")
    ping_until_pong(ros_domain)
    # Keep a participant alive in this process while looking, so its sockets are open.
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    try:
        # Hold the node: the RMW destroys the context's participant (and its sockets) with its last node, and
        # an unreferenced node goes whenever the garbage collector next runs.
        looker = rclpy.create_node("looker", context=ctx)
        mine = psutil.Process().net_connections(kind="inet")
        theirs = psutil.Process(proc.pid).net_connections(kind="inet")
        assert mine and theirs, "expected DDS sockets in both processes"
        assert non_loopback_sockets() == []
        assert non_loopback_sockets(proc.pid) == []
        looker.destroy_node()
    finally:
        ctx.try_shutdown()


def test_the_dds_profile_gives_the_command_topics_and_only_them_a_short_heartbeat():
    """rmw_fastrtps gives a writer the profile named after its topic's full name: those of the profile must be
    the rig's command topics as named in freefall_common.names, and announce sooner than the default writer."""
    import xml.etree.ElementTree as ElementTree

    from freefall_common import names

    ns = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ElementTree.parse(os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"]).getroot()

    def heartbeat_ns(writer: ElementTree.Element) -> int:
        period = writer.find("dds:times/dds:heartbeatPeriod", ns)
        assert period is not None, writer.get("profile_name")
        return int(period.findtext("dds:sec", "0", ns)) * 1_000_000_000 + int(period.findtext("dds:nanosec", "0", ns))

    writers = root.findall("dds:profiles/dds:data_writer", ns)
    default = next(w for w in writers if w.get("is_default_profile") == "true")
    by_topic = {w.get("profile_name"): w for w in writers if w is not default}
    assert set(by_topic) == {"/" + t for t in (names.CMD_RELEASE, names.CMD_FLIGHT_CONDITION, names.CMD_FAULT)}
    assert all(heartbeat_ns(w) < heartbeat_ns(default) for w in by_topic.values())


INNER_TESTS = textwrap.dedent("""
    import sys, time
    from pathlib import Path

    def test_fails_with_a_node_running(node_process):
        proc = node_process([sys.executable, "-c", "import time; time.sleep(600)"], name="sleeper")
        Path("{pidfile}").write_text(str(proc.pid))
        assert False, "deliberate failure"

    def test_hangs_with_a_node_running(node_process):
        proc = node_process([sys.executable, "-c", "import time; time.sleep(600)"], name="sleeper")
        Path("{pidfile}").write_text(str(proc.pid))
        time.sleep(600)
""")


def _gone(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_teardown_stops_nodes_of_a_failing_test(pytester):
    pidfile = pytester.path / "pid"
    pytester.makepyfile(INNER_TESTS.format(pidfile=pidfile))
    result = pytester.runpytest_subprocess("-p", "freefall_rig.pytest_plugin", "-k", "fails")
    result.assert_outcomes(failed=1)
    pid = int(pidfile.read_text())
    assert wait_for(lambda: _gone(pid), timeout=5.0), f"node {pid} outlived its failed test"


def test_node_dies_with_a_killed_test_run(pytester):
    """Even SIGKILL of the whole test run (no teardown at all) leaves no node behind."""
    pidfile = pytester.path / "pid"
    pytester.makepyfile(INNER_TESTS.format(pidfile=pidfile))
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pytest",
            "-p",
            "freefall_rig.pytest_plugin",
            "-k",
            "hangs",
            "-p",
            "no:cacheprovider",
            str(pytester.path),
        ],
        cwd=pytester.path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        assert wait_for(lambda: pidfile.exists() and pidfile.read_text(), timeout=30.0)
        pid = int(pidfile.read_text())
        assert psutil.pid_exists(pid)
        run.send_signal(signal.SIGKILL)
        run.wait()
        assert wait_for(lambda: _gone(pid), timeout=5.0), f"node {pid} outlived the killed test run"
    finally:
        run.kill()
        run.wait()


@pytest.mark.unit
def test_a_child_whose_parent_ended_before_it_asked_to_end_with_it_ends_at_once():
    """The kernel sends the parent-death signal only for a parent that ends after the request: a child that makes
    it late (a busy machine, between fork and exec) must see that and end itself. In the suite a console node
    started as its command was SIGKILLed lived on."""
    code = textwrap.dedent(
        """
        import os, time
        from freefall_common.processes import end_with
        parent = os.getpid()
        child = os.fork()
        if child == 0:
            os.close(1), os.close(2)  # (the test reads the parent's output to its end)
            time.sleep(1.0)  # the parent has ended by now
            end_with(parent)
            time.sleep(600)
            os._exit(0)
        print(child, flush=True)
        os._exit(0)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30, check=True).stdout
    child = psutil.Process(int(out))
    try:
        _, alive = psutil.wait_procs([child], timeout=10)
        assert not alive, "the orphan slept on"
    finally:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()


HOLD_A_CLUSTER = """
import time
from freefall_studies.cluster import loopback_cluster
with loopback_cluster(1):
    time.sleep(600)
"""


@pytest.mark.parametrize(
    ("argv", "started"),
    [
        (["-m", "freefall_cli", "bench", "model", "--load", "2", "--min-seconds", "60"], 2),  # its two busy loops
        (["-m", "freefall_cli", "console", "--with-rig", "fast", "--port", "0"], 3),  # the rig's nodes, the console's
        (["-c", HOLD_A_CLUSTER], 3),  # a Dask scheduler, the worker command and its worker (a bench sweep's, a test's)
    ],
    ids=["bench's CPU load", "console with a rig", "a loopback Dask cluster"],
)
def test_a_killed_command_leaves_none_of_its_processes_behind(tmp_path, argv, started):
    """SIGKILL (no handler runs): every process the command started ends too. The busy loops of ``bench --load``
    spun on for good before, the console's node kept its port, and a cluster's scheduler and workers lived on."""
    # the console's recording goes to <root>/runs, and a cluster's scratch to TMPDIR (a killed holder leaves it)
    env = {**os.environ, "FREEFALL_ROOT": str(tmp_path), "TMPDIR": str(tmp_path)}
    command = subprocess.Popen([sys.executable, *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children: list[psutil.Process] = []
    try:

        def all_started() -> bool:
            children[:] = psutil.Process(command.pid).children(recursive=True)
            return len(children) >= started

        assert wait_for(all_started, timeout=60.0), f"{len(children)} of {started} processes started"
        command.kill()
        command.wait()
        _, alive = psutil.wait_procs(children, timeout=20)
        assert not alive, [" ".join(p.cmdline())[:80] for p in alive]
    finally:
        command.kill()
        command.wait()
        for child in children:
            with contextlib.suppress(psutil.NoSuchProcess):
                child.kill()


def test_the_bench_latency_baseline_answers_a_release_at_once(node_process, ros_domain):
    from freefall_cli.baseline_node import BASELINE_NODE
    from freefall_rig.client import RigClient

    node_process([sys.executable, "-m", "freefall_cli.baseline_node"], name="baseline")
    with RigClient(ros_domain, listener=BASELINE_NODE) as client:  # commands wait for it, not for a sim
        client.wait_for_sim(30)
        assert client.reset().success
        client.wait_for(lambda: client.latest().gears[0].phase == 0, 5, "an up-locked state after the reset")
        mark = client.state_count()
        client.release(["nose_gear"])
        moving = client.wait_for_state(lambda s: s.gears[0].phase == 1, 5, "IN_TRANSIT", after=mark)
        assert [g.phase for g in moving.gears[1:]] == [0, 0]  # only the gear released moves
        client.release()
        client.wait_for_state(lambda s: all(g.phase == 1 for g in s.gears), 5, "every gear IN_TRANSIT")


LOOPBACK_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <transport_descriptors>
    <transport_descriptor><transport_id>udp</transport_id><type>UDPv4</type>
      <interfaceWhiteList><address>{address}</address></interfaceWhiteList></transport_descriptor>{extra}
  </transport_descriptors>
  <participant profile_name="p" is_default_profile="true"><rtps>
    <userTransports><transport_id>udp</transport_id></userTransports>
    <useBuiltinTransports>{builtin}</useBuiltinTransports>
  </rtps></participant>
</profiles></dds>
"""


@pytest.mark.parametrize(
    ("fields", "problem"),
    [
        ({}, None),
        ({"address": "192.168.1.10"}, "not loopback-only"),
        ({"builtin": "true"}, "built-in transports are enabled"),
        (
            {"extra": "<transport_descriptor><transport_id>shm</transport_id><type>SHM</type></transport_descriptor>"},
            "shared-memory transport",
        ),
    ],
)
def test_doctor_judges_the_dds_profile_in_force(tmp_path, monkeypatch, fields, problem):
    """The rig's own profile passes; a profile that would let traffic off loopback (another interface, the
    built-in transports) or that has shared memory is named for it."""
    from freefall_rig.loopback import PROFILE_ENV, profile_in_force

    assert profile_in_force().problems == ()  # the profile this suite runs on
    values = {"address": "127.0.0.1", "builtin": "false", "extra": "", **fields}
    path = tmp_path / "profile.xml"
    path.write_text(LOOPBACK_PROFILE.format(**values))
    monkeypatch.setenv(PROFILE_ENV, str(path))
    summary = profile_in_force()
    if problem is None:
        assert summary.problems == () and summary.transports == ("UDPv4",)
    else:
        assert len(summary.problems) == 1 and problem in summary.problems[0], summary.problems
