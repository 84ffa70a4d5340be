"""freefall_monitor with freefall_sim (subprocesses, launch-free): verdicts, indication, watchdog, bags."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from freefall_common import names
from freefall_common.gears import GEAR_IDS
from freefall_interfaces.msg import ExtensionReport, FaultCommand
from freefall_interfaces.srv import Record
from freefall_rig.client import RigClient, stamp_seconds
from freefall_rig.launching import node_executable
from freefall_sim.model import load_nominal, run_extension

ROOT = Path(os.environ["FREEFALL_ROOT"])
SIM = node_executable(*names.EXECUTABLES["sim"])
MONITOR = node_executable(*names.EXECUTABLES["monitor"])
TICK = 0.01


def ros_args(**params: object) -> list[str]:
    out = ["--ros-args"]
    for key, value in params.items():
        out += ["-p", f"{key}:={value}"]
    return out


@pytest.fixture
def nodes(node_process, ros_domain, tmp_path):
    """Factory: start monitor (recording into tmp_path/bag) and sim; returns (sim, monitor, client, bag)."""
    clients = []

    def start(sim_mode: str = "fast", monitor_params: dict | None = None, sim_params: dict | None = None):
        bag = tmp_path / "bag"
        monitor = node_process(
            [str(MONITOR), *ros_args(bag_dir=str(tmp_path), **(monitor_params or {}))], name="monitor"
        )
        client = RigClient(ros_domain)
        clients.append(client)
        client.wait_for(lambda: client.node.count_publishers(names.INDICATION) > 0, 20, "freefall_monitor")
        assert client.call(
            Record, names.service_of(names.MONITOR_NODE, names.RECORD), Record.Request(path=str(bag), start=True)
        ).success
        sim = node_process([str(SIM), *ros_args(mode=sim_mode, **(sim_params or {}))], name="sim")
        if sim_mode == "lockstep":  # states come with steps: step until the monitor has seen one
            client.wait_for(lambda: client.node.count_publishers(names.RIG_STATE) > 0, 20, "freefall_sim")
            client.wait_for(lambda: client.step(1).success and bool(client.indications), 20, "a stepped state judged")
        client.wait_for_sim(20)
        # the monitor publishes its indication once it has seen a state: from then on it follows the sim
        client.wait_for(lambda: client.indications, 20, "the monitor's first indication")
        return sim, monitor, client, bag

    yield start
    for client in clients:
        client.close()


def replay_json(bag: Path) -> dict:
    import json

    result = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "replay", str(bag), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode in (0, 1), result.stderr
    return json.loads(result.stdout)


def ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def all_locked(state) -> bool:
    return all(g.phase == 2 for g in state.gears)


def test_live_verdict_and_replay_of_its_bag_agree_exactly(nodes):
    # limits of its own: the replay can only agree if it judges with the limits recorded in the bag
    sim, monitor, client, bag = nodes("fast", monitor_params={"lock_energy_max": "[119.0, 59.0, 58.0]"})
    client.release()
    client.wait_for(lambda: client.reports, 60, "the monitor's report")
    live = client.reports[-1]
    assert live.passed, live.summary
    assert "[2, 119] J" in live.summary and "[2, 58] J" in live.summary
    assert [e.gear_id for e in live.events] == list(GEAR_IDS)
    monitor.stop()
    sim.stop()  # without its monitor a fast sim runs free: two cores' worth while the bag is replayed
    replayed = replay_json(bag)
    assert replayed["report"]["passed"] == live.passed
    assert replayed["report"]["summary"] == live.summary
    for event in live.events:
        gear = replayed["gears"][event.gear_id]
        assert gear["extension_time"] == event.extension_time
        assert gear["kinetic_energy_at_lock"] == event.kinetic_energy_at_lock
        assert gear["detail"] == event.detail
    assert replayed["recorded_report"]["summary"] == live.summary
    # and the times, energies and peaks are the model's own (the sim sends its solver-located lock and peaks), not
    # tick samples (those would be ~0.5 J off at the nose): bit for bit those of an offline run
    params = load_nominal()
    offline = run_extension(params, params.nominal_flight()).gears
    for event in live.events:
        for key in ("extension_time", "kinetic_energy_at_lock", "peak_angular_velocity", "peak_pressure"):
            assert getattr(event, key) == getattr(offline[event.gear_id], key), (event.gear_id, key)
    # and the same bag damaged in the middle: the replay says so, and its verdict is not a bare PASS
    file = next(bag.glob("*.mcap"))
    data = bytearray(file.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 4096] = os.urandom(4096)
    file.write_bytes(bytes(data))
    damaged = replay_json(bag)
    assert damaged["damaged"] and damaged["damage"] and not damaged["report"]["passed"]
    assert damaged["report"]["summary"].startswith("DAMAGED RECORDING")


def test_a_record_request_that_cannot_start_leaves_the_recording_going(node_process, ros_domain, tmp_path):
    """A new recording where none can be made (an unwritable path, the current bag's own path): refused, and the
    current recording goes on (the monitor closed it first, and recorded nothing more)."""
    node_process([str(MONITOR), *ros_args(bag_dir=str(tmp_path))], name="monitor")
    client = RigClient(ros_domain)
    try:
        client.wait_for(lambda: client.node.count_publishers(names.INDICATION) > 0, 20, "freefall_monitor")
        service = names.service_of(names.MONITOR_NODE, names.RECORD)
        bag = tmp_path / "bag"
        assert client.call(Record, service, Record.Request(path=str(bag), start=True)).success
        for path in ("/proc/forbidden/bag", str(bag)):
            refused = client.call(Record, service, Record.Request(path=path, start=True))
            assert not refused.success and f"still recording to {bag}" in refused.message, refused.message
        stopped = client.call(Record, service, Record.Request(start=False))
        assert stopped.success and stopped.path == str(bag), stopped.message
    finally:
        client.close()


def test_bag_opens_with_an_independent_reader_and_holds_every_tick(nodes):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    sim, monitor, client, bag = nodes("fast", sim_params={"wait_for_monitor": "true"})  # records from tick 1
    client.release()
    client.wait_for(lambda: client.reports, 60, "the monitor's report")
    # Stop the sim, then let the monitor take what it has queued: it calls the data stale only once it has gone
    # stale_timeout without a state to process, so by then its bag holds every state that reached it.
    sim.stop()
    client.wait_for(lambda: "GEAR DATA STALE" in client.indications[-1].messages, 60, "the monitor's queue drained")
    monitor.stop()
    files = sorted(bag.glob("*.mcap"))
    assert files
    counts: dict[str, int] = {}
    stamps = []
    for file in files:
        with file.open("rb") as handle:
            reader = make_reader(handle, decoder_factories=[DecoderFactory()])
            for _schema, channel, _message, decoded in reader.iter_decoded_messages():
                topic = names.relative(channel.topic)  # counted by the rig's names
                counts[topic] = counts.get(topic, 0) + 1
                if topic == names.RIG_STATE:
                    stamps.append(stamp_seconds(decoded.header.stamp))
                    assert len(decoded.gears) == 3
    for topic in (
        names.RIG_STATE,
        names.JOINT_STATES,
        names.CLOCK,
        names.DIAGNOSTICS,
        names.CMD_RELEASE,
        names.LOCK_EVENTS,
        names.REPORT,
        names.INDICATION,
    ):
        assert counts.get(topic, 0) > 0, topic
    # one state per 10 ms tick over the recorded span, none missing, and one /joint_states and /clock each
    span = round((stamps[-1] - stamps[0]) / TICK) + 1
    assert counts[names.RIG_STATE] == span
    assert all(abs(b - a - TICK) < 1e-6 for a, b in zip(stamps, stamps[1:]))
    assert stamps[0] == pytest.approx(TICK)  # the sim waited for the monitor: the bag starts at the first tick
    # /joint_states and /clock come with every state, to the last tick: a stopping sim lets its readers take
    # what it published (its writers send from a thread that trails a fast sim)
    assert counts[names.JOINT_STATES] == counts[names.RIG_STATE]
    assert counts[names.CLOCK] == counts[names.RIG_STATE]
    assert counts[names.LOCK_EVENTS] == 3 and counts[names.REPORT] == 1


def test_both_nodes_stop_cleanly_on_sigint_after_an_extension(nodes):
    """A node's shutdown is part of its run: exit status 0 and no traceback, after it has ticked, judged and
    recorded (a sim whose own attribute hid rclpy's timer list raised at every stop)."""
    sim, monitor, client, _ = nodes("fast")
    client.release()
    client.wait_for(lambda: client.reports, 60, "the monitor's report")
    for process in (sim, monitor):
        assert process.stop() == 0, process.log_text()[-2000:]
        assert "Traceback" not in process.log_text()


def test_limits_a_gear_cannot_meet_fail_with_the_reason(nodes):
    _, _, client, _ = nodes(
        "fast", monitor_params={"lock_energy_max": "[100.0, 100.0, 5.0]", "max_extension_time": "[5.0, 15.0, 15.0]"}
    )
    client.release()
    client.wait_for(lambda: client.reports, 60, "the monitor's report")
    report = client.reports[-1]
    assert not report.passed
    assert list(report.failed_gear_ids) == ["nose_gear", "right_main_gear"]
    events = {e.gear_id: e for e in report.events}
    assert not events["nose_gear"].time_ok and events["nose_gear"].detail == "not down-locked within 5 s"
    assert not events["right_main_gear"].energy_ok and "above 5 J" in events["right_main_gear"].detail
    assert events["left_main_gear"].time_ok and events["left_main_gear"].energy_ok


def test_downlock_sensor_failure_shows_gear_disagree(nodes):
    _, _, client, _ = nodes("fast", monitor_params={"disagree_time": 1.0})
    client.fault("left_main_gear", FaultCommand.DOWNLOCK_SENSOR_FAIL)
    client.wait_for_state(lambda s: FaultCommand.DOWNLOCK_SENSOR_FAIL in s.active_faults, 10, "the fault in force")
    client.release()
    client.wait_for(lambda: any("GEAR DISAGREE" in i.messages for i in client.indications), 60, "GEAR DISAGREE")
    indication = next(i for i in client.indications if "GEAR DISAGREE" in i.messages)
    assert list(indication.lights)[1] == 1  # the left main gear's light is red ...
    assert list(indication.lights)[2] == 2  # ... the right one green
    client.wait_for(lambda: client.reports, 60, "the report")
    assert client.reports[-1].passed, client.reports[-1].summary  # the physics passed; only the sensor failed


def test_uplock_jam_shows_gear_not_down(nodes):
    _, _, client, _ = nodes("fast", monitor_params={"max_extension_time": "[3.0, 15.0, 15.0]"})
    client.fault("nose_gear", FaultCommand.UPLOCK_JAM)
    client.wait_for_state(lambda s: FaultCommand.UPLOCK_JAM in s.active_faults, 10, "the fault in force")
    client.release()
    client.wait_for(lambda: any("GEAR NOT DOWN" in i.messages for i in client.indications), 60, "GEAR NOT DOWN")
    client.wait_for(lambda: client.reports, 60, "the report")
    report = client.reports[-1]
    assert "nose_gear" in report.failed_gear_ids
    assert "not down-locked" in {e.gear_id: e for e in report.events}["nose_gear"].detail


def test_watchdog_trips_when_the_sim_stops_and_clears_when_it_returns(nodes, node_process):
    sim, _, client, _ = nodes("fast", monitor_params={"stale_timeout": 0.5})
    sim.stop()

    def stale() -> bool:
        return any(
            s.level == b"\x02" or s.level == 2
            for d in client.diagnostics
            for s in d.status
            if s.name.endswith("watchdog")
        ) and any("GEAR DATA STALE" in i.messages for i in client.indications)

    client.wait_for(stale, 15, "watchdog ERROR and GEAR DATA STALE")
    mark = len(client.indications)
    node_process([str(SIM), *ros_args(mode="fast")], name="sim2")
    client.wait_for(
        lambda: any("GEAR DATA STALE" not in i.messages for i in client.indications[mark:]),
        20,
        "indication without GEAR DATA STALE",
    )


def test_sigkill_mid_recording_loses_at_most_the_last_second(nodes):
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    sim, monitor, client, bag = nodes("realtime")
    released = stamp_seconds(client.latest().header.stamp)
    client.release()
    client.wait_for_state(lambda s: stamp_seconds(s.header.stamp) > released + 4.0, 20, "4 s of the extension")
    killed_at = time.monotonic()
    monitor.send_signal(signal.SIGKILL)
    client.wait_for(lambda: not monitor.is_running(), 10, "the monitor gone")
    with client._lock:
        old_enough = [ns(s.header.stamp) for s, t in zip(client.states, client.state_arrivals) if t < killed_at - 1.0]
    result = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "bag", "recover", str(bag)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert "recovered" in result.stdout
    with Reader(bag) as reader:
        connection = [c for c in reader.connections if c.topic == names.absolute(names.RIG_STATE)]
        from freefall_common.typestore import rig_typestore

        store = rig_typestore()
        recorded = {
            ns(store.deserialize_cdr(d, c.msgtype).header.stamp) for c, _, d in reader.messages(connections=connection)
        }
        total = reader.message_count
    counted = 0
    for file in sorted(bag.glob("*.mcap")):
        with file.open("rb") as handle:
            counted += sum(1 for _ in make_reader(handle).iter_messages())
    assert counted == total
    # from the first state the monitor recorded (the client may have seen a few before the monitor's
    # subscription matched) to one second before the kill, nothing is missing
    old_enough = [t for t in old_enough if t >= min(recorded)]
    missing = [t for t in old_enough if t not in recorded]
    assert len(old_enough) > 200 and not missing


def test_a_sim_restarted_under_the_monitor_interrupts_its_extension_and_the_next_one_is_judged(nodes, node_process):
    sim, _, client, _ = nodes("realtime", monitor_params={"stale_timeout": 0.5})
    first = client.latest().session_id
    released = stamp_seconds(client.latest().header.stamp)
    client.release()
    client.wait_for_state(lambda s: stamp_seconds(s.header.stamp) > released + 3.0, 20, "3 s of the extension")
    sim.send_signal(signal.SIGKILL)
    client.wait_for(lambda: not sim.is_running(), 10, "the sim gone")
    client.wait_for(lambda: "GEAR DATA STALE" in client.indications[-1].messages, 10, "GEAR DATA STALE")
    mark = len(client.indications)
    # the new sim at four times real time: its whole extension, judged from its own lock fields, in ~2 s of wall
    node_process([str(SIM), *ros_args(mode="realtime", real_time_factor=4.0)], name="sim2")
    client.wait_for(lambda: client.reports, 20, "a report on the interrupted extension")
    interrupted = client.reports[-1]
    assert interrupted.outcome == ExtensionReport.INTERRUPTED and not interrupted.passed
    assert "restarted" in interrupted.summary, interrupted.summary
    assert "not down-locked" not in interrupted.summary  # interrupted, not timed out
    restarted = client.wait_for_state(lambda s: s.session_id != first, 10, "the new sim's state")
    assert all(g.phase == 0 for g in restarted.gears)
    time.sleep(2.0)  # a window in which a wrong monitor would keep timing the dead sim's release
    assert not any("GEAR NOT DOWN" in i.messages for i in client.indications[mark:])
    client.wait_delivered()
    client.release()
    client.wait_for(lambda: len(client.reports) == 2, 30, "the next extension's report")
    judged = client.reports[-1]
    assert judged.outcome == ExtensionReport.JUDGED and judged.passed, judged.summary
    # the report and the lock events are on different topics: the last event may arrive after the report
    client.wait_for(lambda: len(client.lock_events) >= 3, 5, "the new extension's three lock events")
    assert len(client.lock_events) == 3  # the dead sim's extension gave none; the new one gives all three


def test_a_monitor_restarted_mid_extension_still_judges_it(nodes, node_process, tmp_path):
    # twice real time (stamps are the wall clock): the extension, 8.65 s of sim time, in 4.3 s
    sim, monitor, client, _ = nodes("realtime", sim_params={"real_time_factor": 2.0})
    released = stamp_seconds(client.latest().header.stamp)
    client.release()
    client.wait_for_state(lambda s: stamp_seconds(s.header.stamp) > released + 1.5, 20, "3 s of the extension")
    monitor.send_signal(signal.SIGKILL)
    client.wait_for(lambda: not monitor.is_running(), 10, "the monitor gone")
    node_process([str(MONITOR), *ros_args(bag_dir=str(tmp_path / "second"))], name="monitor2")
    client.wait_for(lambda: client.reports, 30, "the new monitor's report")
    report = client.reports[-1]
    assert report.outcome == ExtensionReport.JUDGED and report.passed, report.summary
    assert "joined" in report.summary
    offline = run_extension(load_nominal(), load_nominal().nominal_flight()).gears
    for event in report.events:  # judged from the sim's own release, lock and peaks: exact
        assert event.extension_time == offline[event.gear_id].extension_time
        assert event.peak_angular_velocity == offline[event.gear_id].peak_angular_velocity


def test_a_lockstep_sim_waiting_for_its_step_is_alive(nodes):
    # the default 1 s: 0.5 s was once exceeded by the heartbeats' own gap on a machine running three test workers
    _, _, client, _ = nodes("lockstep", monitor_params={"stale_timeout": 1.0})
    mark = len(client.indications), len(client.diagnostics)
    time.sleep(3.5)  # three stale timeouts and more without a step
    assert client.indications[mark[0] :], "the monitor goes on indicating"
    assert not any("GEAR DATA STALE" in i.messages for i in client.indications[mark[0] :])
    watchdogs = [s for d in client.diagnostics[mark[1] :] for s in d.status if s.name.endswith("watchdog")]
    assert watchdogs and all(s.level == DiagnosticStatus.OK for s in watchdogs)
