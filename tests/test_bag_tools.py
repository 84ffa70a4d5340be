"""``freefall bag play`` and ``freefall bag export`` on a recorded extension."""

import csv
import math
import os
import re
import subprocess
import sys
import time

import pytest
from doctables import documented

from freefall_common import names
from freefall_common.gears import GEAR_IDS
from freefall_monitor.reading import bag_info, read_messages
from freefall_rig.client import RigClient
from freefall_rig.launching import node_executable

MONITOR = node_executable(*names.EXECUTABLES["monitor"])
SIM_TOPICS = [names.RIG_STATE, names.JOINT_STATES, names.CLOCK, names.HEARTBEAT, names.CMD_RELEASE]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A nominal extension recorded by a fast rig (module-wide: it takes a few seconds)."""
    from freefall_rig.rig import Rig

    work = tmp_path_factory.mktemp("recording")
    with Rig("fast", bag_dir=work / "bag") as rig:
        rig.release()
        report = rig.wait_report()
        bag = rig.bag
    return bag, report


def freefall(*argv: str, timeout: float = 120.0, env: dict | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "freefall_cli", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def test_export_writes_one_csv_per_topic_with_units_and_every_message(recording, tmp_path):
    bag, _ = recording
    result = freefall("bag", "export", str(bag), "--csv", str(tmp_path / "csv"))
    assert result.returncode == 0, result.stderr
    info = bag_info(bag)
    files = {p.name: p for p in (tmp_path / "csv").glob("*.csv")}
    assert set(files) == {t.strip("/").replace("/", "__") + ".csv" for t in info["topics"]}
    with files["freefall__state.csv"].open() as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    assert len(body) == info["topics"]["/" + names.RIG_STATE]["count"]
    for column in (
        "log_time (s)",
        "gears[0].angle (rad)",
        "gears[2].angular_velocity (rad/s)",
        "gears[1].kinetic_energy (J)",
        "hydraulics.actuators[0].extend_chamber_pressure (Pa)",
        "flight_condition.true_airspeed (m/s)",
        "header.stamp.sec (s)",
        "gears[0].gear_id",
    ):
        assert column in header, column
    # the values are the recorded ones
    states = [msg for _, _, msg in read_messages(bag, {names.RIG_STATE})]
    angle = header.index("gears[0].angle (rad)")
    assert [float(row[angle]) for row in body] == [s.gears[0].angle for s in states]
    assert float(body[-1][angle]) == pytest.approx(math.pi / 2)
    with files["joint_states.csv"].open() as handle:
        assert "position[1] (rad)" in next(csv.reader(handle))


def test_play_feeds_a_fresh_monitor_to_the_recorded_verdict_at_four_times_the_speed(
    recording, node_process, ros_domain, tmp_path
):
    bag, recorded = recording
    monitor = node_process(
        [str(MONITOR), "--ros-args", "-p", "record:=false", "-p", "use_sim_time:=true", "-p", f"bag_dir:={tmp_path}"],
        name="monitor",
    )
    with RigClient(ros_domain) as client:
        client.wait_for(lambda: client.node.count_publishers(names.INDICATION) > 0, 20, "freefall_monitor")
        # the sim's topics only: the recorded verdict must come from the fresh monitor, not from the bag
        result = freefall("bag", "play", str(bag), "--rate", "4", "--topics", *SIM_TOPICS, timeout=60)
        assert result.returncode == 0, result.stderr
        client.wait_for(lambda: client.reports, 20, "the fresh monitor's report")
        fresh = client.reports[-1]
    assert monitor.is_running()
    assert fresh.passed == recorded.passed
    assert list(fresh.failed_gear_ids) == list(recorded.failed_gear_ids)
    # the same extension: per-gear times and energies as recorded (the sim's own lock, replayed)
    fresh_events = {e.gear_id: (e.extension_time, e.kinetic_energy_at_lock) for e in fresh.events}
    assert set(fresh_events) == set(GEAR_IDS)
    assert fresh_events == {e.gear_id: (e.extension_time, e.kinetic_energy_at_lock) for e in recorded.events}
    assert fresh.summary == recorded.summary
    played = re.search(r"played (\d+) messages in 1 pass\(es\), ([\d.]+) s", result.stdout)
    assert played, result.stdout
    span = bag_info(bag)["duration"]
    assert float(played[2]) == pytest.approx(span / 4, abs=0.5)  # a quarter of the recorded time
    topics = bag_info(bag)["topics"]
    assert int(played[1]) == sum(topics["/" + t]["count"] for t in SIM_TOPICS if "/" + t in topics)


def test_play_refuses_bad_options_and_recordings_naming_them(recording, tmp_path):
    bag, _ = recording
    result = freefall("bag", "play", str(bag), "--rate", "0")
    assert result.returncode == 2 and "--rate 0: allowed [0.01, 1000]" in result.stderr
    result = freefall("bag", "play", str(tmp_path / "none"))
    assert result.returncode == 2 and "no such" in result.stderr
    result = freefall("bag", "play", str(bag), "--topics", "/no/such/topic")
    assert result.returncode == 2 and "/no/such/topic" in result.stderr


def test_rig_keeps_its_plots_and_logs_in_the_bag_it_was_given(tmp_path):
    bag = tmp_path / "out" / "mybag"
    result = freefall("rig", "--bag", str(bag), timeout=180)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["mybag"]  # nothing beside it
    assert {p.name for p in (bag / "plots").iterdir()} >= {"summary.png", "angles.png", "kinetic_energy.png"}
    assert {p.name for p in (bag / "logs").iterdir()} == {"sim.log", "monitor.log"}
    assert bag_info(bag)["topics"]["/" + names.REPORT]["count"] == 1  # still one readable recording
    replayed = freefall("replay", str(bag), "--json")
    assert replayed.returncode == 0 and '"passed": true' in replayed.stdout


@pytest.mark.unit
def test_the_players_stop_signal_comes_through_while_its_thread_holds_the_events_lock():
    # `bag play --loop` hung on a SIGINT now and then (a test waited 30 s for it): its handler called
    # stop.set(), in the main thread, which the signal had caught inside stop.wait() holding the event's lock.
    import signal
    import threading

    from freefall_cli.replay import stop_handler

    stop = threading.Event()
    handler = stop_handler(stop)

    def signalled_inside_wait() -> None:
        with stop._cond:  # type: ignore[attr-defined]  # where Event.wait holds it when the signal comes
            handler(signal.SIGINT, None)
        stop.wait(5.0)

    main = threading.Thread(target=signalled_inside_wait, daemon=True)  # daemon: a deadlock must not hang pytest
    main.start()
    main.join(5.0)
    assert not main.is_alive() and stop.is_set()


def test_play_loops_until_stopped_and_starts_where_asked(recording):
    import signal

    bag, _ = recording
    states = [t for _, t, _ in read_messages(bag, {names.RIG_STATE})]
    # --start: only what was recorded from that time on
    # (no subscriber here: a short wait for one, where the default 5 s cost the suite 10 s over both plays)
    result = freefall(
        "bag", "play", str(bag), "--rate", "50", "--start", "5", "--topics", names.RIG_STATE, "--wait", "0.5"
    )
    assert result.returncode == 0, result.stderr
    played = re.search(r"played (\d+) messages", result.stdout)
    assert int(played[1]) == sum(1 for t in states if t - states[0] >= 5e9)
    # --loop: pass after pass until a signal stops it, then a clean exit
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "freefall_cli",
            "bag",
            "play",
            str(bag),
            "--rate",
            "100",
            "--loop",
            "--topics",
            names.RIG_STATE,
            "--wait",
            "0.5",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    for line in process.stdout:  # no subscriber: the whole wait, then it plays (however busy the machine)
        if "playing anyway" in line:
            break
    time.sleep(1.5)  # passes of ~0.1 s
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=30)
    assert process.returncode == 0
    passes = int(re.search(r"in (\d+) pass\(es\)", out)[1])
    assert passes >= 3


def test_play_with_clock_publishes_the_recordings_time(recording, ros_domain):
    bag, _ = recording
    info = bag_info(bag)
    end = info["start"] + info["duration"]
    stamps: list[float] = []
    with RigClient(ros_domain) as client:
        from rosgraph_msgs.msg import Clock

        client.node.create_subscription(
            Clock, "/clock", lambda m: stamps.append(m.clock.sec + m.clock.nanosec * 1e-9), 1000
        )
        result = freefall("bag", "play", str(bag), "--rate", "4", "--clock", "--topics", names.RIG_STATE, timeout=60)
        assert result.returncode == 0, result.stderr
        # the player has sent them all; this executor may still be taking them (one a wake-up, on a busy machine)
        client.wait_for(lambda: stamps and stamps[-1] >= end - 0.02, 30, "the recording's last clock")
    assert all(b >= a for a, b in zip(stamps, stamps[1:]))  # the clock never goes back
    assert stamps[0] == pytest.approx(info["start"], abs=0.1)  # from the recording's start ...
    assert stamps[-1] == pytest.approx(end, abs=0.02)  # ... to its end
    assert len(stamps) >= 0.9 * info["duration"] / 0.01  # at 100 Hz of recorded time


def test_replay_of_a_recording_damaged_where_its_extension_ended_says_so(recording, tmp_path):
    import json
    import shutil

    from mcap.reader import make_reader

    bag, report = recording
    copy = tmp_path / "damaged"
    shutil.copytree(bag, copy)
    file = next(copy.glob("*.mcap"))
    with file.open("rb") as handle:
        chunks = make_reader(handle).get_summary().chunk_indexes
    first_lock_ns = min(e.lock_time.sec * 1_000_000_000 + e.lock_time.nanosec for e in report.events)
    first_lock_ns -= 1_000_000_000  # from a second before it: the chunk that holds the lock is damaged too
    data = bytearray(file.read_bytes())
    damaged = 0
    for chunk in chunks:  # every chunk from the one holding the first lock on: the locks and the report
        if chunk.message_end_time >= first_lock_ns:
            start, end = chunk.chunk_start_offset + 64, chunk.chunk_start_offset + chunk.chunk_length
            data[start:end] = os.urandom(end - start)  # its compressed records, past the chunk's own header
            damaged += 1
    assert damaged and len(chunks) > damaged  # the release and the fall before the first lock stay readable
    file.write_bytes(bytes(data))
    result = freefall("replay", str(copy), "--json")
    assert result.returncode == 1, result.stderr  # a verdict that failed, not an error
    document = json.loads(result.stdout)
    assert document["damaged"] and document["damage"] and not document["report"]["passed"]
    assert document["report"]["summary"].startswith("DAMAGED RECORDING")
    assert "no completed extension" in document["report"]["summary"]
    assert set(document) | {"plots"} == {key for (key,) in documented("freefall replay --json", 1)}


def test_replay_of_a_recording_whose_own_report_is_missing_is_not_a_pass(recording, tmp_path):
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    from freefall_cli.replay import replay_document

    bag, report = recording
    whole, _ = replay_document(bag)
    assert set(whole) | {"plots"} == {key for (key,) in documented("freefall replay --json", 1)}  # as documented
    assert whole["agrees_with_recording"] and whole["passed"]
    assert whole["recorded_reports"] == [
        {"passed": report.passed, "failed_gear_ids": list(report.failed_gear_ids), "summary": report.summary}
    ]
    # the same recording without the live monitor's report: the states still give the PASS, the rig's verdict
    # is not in it to agree with
    copy = tmp_path / "no_report"
    with Reader(bag) as reader, Writer(copy, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        kept = {
            c.id: writer.add_connection(
                c.topic,
                c.msgtype,
                msgdef=c.msgdef.data,
                rihs01=c.digest,
                offered_qos_profiles=c.ext.offered_qos_profiles,
            )
            for c in reader.connections
            if c.topic != "/" + names.REPORT
        }
        for connection, stamp, data in reader.messages():
            if connection.id in kept:
                writer.write(kept[connection.id], stamp, data)
    document, _ = replay_document(copy)
    assert document["report"]["passed"] and not document["damaged"]
    assert document["recorded_reports"] == [] and not document["agrees_with_recording"]
    assert not document["passed"]
    result = freefall("replay", str(copy))
    assert result.returncode == 1
    assert "NOT REPRODUCED: the recording's own monitor reported 0 extension(s) (nothing)" in result.stdout
