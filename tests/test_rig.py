"""The rig's pace against real nodes: a wait on sim time also waits for the monitor's judgement of it, and fast
mode keeps within ``fast_max_lead`` of the monitor (running free once the monitor falls silent)."""

import os
import signal
import time

import pytest

from freefall_rig.client import stamp_seconds
from freefall_rig.rig import RigError

TICK = 0.01  # s, the sim's default tick (100 Hz)


def test_wait_sim_time_waits_for_a_monitor_that_trails_the_sim(rig_factory):
    rig = rig_factory("fast")
    monitor = rig._nodes[0]  # started first
    assert "monitor_node" in monitor.argv[0]
    os.kill(monitor.pid, signal.SIGSTOP)
    try:
        target = rig.sim_now() + 2.0  # ~0.1 s of wall time in fast mode
        with pytest.raises(RigError, match="monitor"):
            rig.wait_sim_time(target, timeout=3.0)
        assert rig.sim_time >= target  # the sim got there; only the monitor's judgement was missing
    finally:
        os.kill(monitor.pid, signal.SIGCONT)
    rig.wait_sim_time(target)
    assert stamp_seconds(rig.indication().header.stamp) >= target


@pytest.mark.parametrize(
    "max_lead, rate, lead",
    [
        (0.5, 100.0, 0.5),  # s of sim time, Hz, the lead kept
        (10.0, 1000.0, 1.0),  # 10,000 ticks: the lead is held to half the tick topics' history, 1000 ticks
    ],
)
def test_fast_mode_holds_within_its_lead_of_a_stalled_monitor_then_runs_free(rig_factory, max_lead, rate, lead):
    from freefall_common.ros import TICK_HISTORY_DEPTH

    tick = 1.0 / rate
    rig = rig_factory("fast", sim_params={"fast_max_lead": max_lead, "publish_rate": rate})
    # Until the sim has heard the monitor it runs free (a monitor that keeps up never makes it wait); its
    # diagnostics show once it has heard one.
    rig.client.wait_for(
        lambda: rig.client.diagnostic_value("monitor_judged_s") is not None, 10.0, "the sim hearing the monitor"
    )
    monitor = rig._nodes[0]
    os.kill(monitor.pid, signal.SIGSTOP)
    try:
        time.sleep(0.3)  # the sim reaches its hold; less than its 1 s of patience
        held = rig.sim_now()  # the newest state: the client takes every state waiting at each wake-up
        # The monitor sends nothing more: the sim held within its lead of the last indication it sent. That one
        # may still be on its way to the client (behind a 1000 Hz sim's states on a busy machine), so wait for it;
        # a sim that ran past its lead leaves no indication that close, and the wait fails.
        rig.client.wait_for(
            lambda: held <= stamp_seconds(rig.indication().header.stamp) + lead + 2 * tick,
            10.0,
            f"indication within {lead} s of the held sim time {held:.3f} s",
        )
        judged = stamp_seconds(rig.indication().header.stamp)
        assert (held - judged) / tick < TICK_HISTORY_DEPTH  # every state it trails by is still in the history
        rig.client.wait_for(lambda: rig.sim_now() > held + 5 * lead, 10.0, "the sim running free")
    finally:
        os.kill(monitor.pid, signal.SIGCONT)
    rig.wait_sim_time(rig.sim_now() + 1.0)  # the monitor catches up, the sim keeps pace with it again


def test_a_fast_mode_recording_is_one_bag_in_sim_time_from_the_first_tick(rig_factory):
    import yaml
    from rosbags.rosbag2 import Reader

    from freefall_common import names
    from freefall_monitor.reading import read_messages

    def monitor_diagnostics(messages: list) -> list:
        return [msg for msg in messages if any(status.hardware_id == names.MONITOR_NODE for status in msg.status)]

    rig = rig_factory("fast")
    rig.release()
    rig.wait_report()
    # the monitor's diagnostics come once a second of wall time (and at a change): one after the states began
    rig.client.wait_for(
        lambda: any(stamp_seconds(m.header.stamp) > 0 for m in monitor_diagnostics(list(rig.client.diagnostics))),
        10,
        "the monitor's diagnostics of a running sim",
    )
    bag = rig.bag
    rig.stop()
    logged = [(log_ns, msg) for _, log_ns, msg in read_messages(bag, {names.RIG_STATE})]
    states = [msg for _, msg in logged]
    assert stamp_seconds(states[0].header.stamp) == pytest.approx(TICK, abs=1e-9)  # the sim waited for the monitor
    ticks = [round(stamp_seconds(state.header.stamp) / TICK) for state in states]
    assert ticks == list(range(1, len(states) + 1))  # and every tick after it is there, once
    # each state logged at its own tick's sim time, however far the monitor trailed the sim
    assert max(abs(log_ns * 1e-9 - stamp_seconds(msg.header.stamp)) for log_ns, msg in logged) < 1e-6
    # and the monitor's own diagnostics stamped as they are logged: at the newest state it had handled, not at its
    # ROS clock (set from /clock only when its executor wakes, and then ahead of the states it has handled)
    own = [(log_ns, msg) for _, log_ns, msg in read_messages(bag, {names.DIAGNOSTICS}) if log_ns >= logged[0][0]]
    own = [(log_ns, msg) for log_ns, msg in own if monitor_diagnostics([msg])]
    assert own and max(abs(log_ns * 1e-9 - stamp_seconds(msg.header.stamp)) for log_ns, msg in own) < 1e-6
    simulated = stamp_seconds(states[-1].header.stamp)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["duration"]["nanoseconds"] * 1e-9 == pytest.approx(simulated, abs=TICK)  # log times are sim time
    with Reader(bag) as reader:  # one bag, opened by rosbags
        report = next(c for c in reader.connections if c.topic == "/" + names.REPORT)
        assert report.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        assert reader.message_count > 3 * len(states)


def test_two_rigs_in_their_own_namespaces_share_a_domain_and_stay_apart(rig_factory):
    from freefall_rig.launching import lease_domain

    with lease_domain() as lease:  # the nodes in this process: four node processes cost more than the test's run
        a = rig_factory("fast", namespace="/rig_a", domain=lease.domain_id, in_process=True)
        b = rig_factory("fast", namespace="/rig_b", domain=lease.domain_id, in_process=True)
        wanted = {"/rig_a/freefall/state", "/rig_b/freefall/state", "/rig_a/clock"}

        def topics() -> set[str]:
            return {name for name, _ in a.client.node.get_topic_names_and_types()}

        # a's client discovers b's nodes on its own time (b's start waited for its own client only): seen once
        # without /rig_b/freefall/state when it looked at once
        a.client.wait_for(lambda: wanted <= topics(), 10.0, f"{', '.join(sorted(wanted))} in a's graph")
        assert "/freefall/state" not in topics()
        a.release()
        report = a.wait_report()
        assert report.passed, report.summary
        b.wait_sim_time(a.sim_time)  # b ran all along: its gears stayed up, its monitor has nothing to report
        assert all(g.phase == 0 and g.release_time.sec == 0 for g in b.latest_state().gears)
        assert not b.client.reports and len(a.client.reports) == 1


def test_wait_phase_waits_for_the_phase_from_now_on_not_one_seen_before(rig_factory):
    """A second extension's wait_phase returns that extension's lock, not the first one's (nor, after a reset,
    the up-locked state of the rig's start)."""
    rig = rig_factory("fast")
    rig.release()
    first_lock = rig.wait_phase("nose_gear", "DOWNLOCKED")
    rig.wait_phase("right_main_gear", "DOWNLOCKED")
    rig.reset()
    assert all(g.phase == 0 for g in rig.latest_state().gears)  # reset returned once the states showed it
    reset_seen = rig.sim_time
    up = rig.wait_phase("nose_gear", "UPLOCKED")
    assert stamp_seconds(up.header.stamp) > stamp_seconds(first_lock.header.stamp)
    # held, the sim cannot reach the release before the wait below looks (running, it passed half a second of
    # sim time while a test thread beside two CPU hogs went from the release to the wait, which then waited for
    # an UPLOCKED that never came again)
    second_release = rig.hold() + 0.5
    rig.release(at=second_release)
    assert rig.wait_phase("nose_gear", "UPLOCKED", timeout=5.0) is not None  # already in phase: at once
    rig.resume()
    second_lock = rig.wait_phase("nose_gear", "DOWNLOCKED")
    assert stamp_seconds(second_lock.header.stamp) > second_release + 6.0 > reset_seen  # its own extension


def test_a_fast_rigs_client_keeps_every_state_in_few_wake_ups(rig_factory):
    """On a fast rig the client's reader rests between wake-ups (each costs CPU the nodes lack) and still keeps
    every state the sim sent. A message of a low-rate topic ends a rest (a wait for a report sees it at once):
    each may add a wake-up."""
    from freefall_rig.client import FAST_MODE_READ_INTERVAL

    rig = rig_factory("fast")
    client = rig.client

    def low_rate() -> int:  # messages kept of the topics whose arrival ends a rest, but the heartbeats
        return len(client.lock_events) + len(client.reports) + len(client.indications) + len(client.diagnostics)

    released_at = rig.hold()
    rig.release(at=released_at)
    woken, began, began_wall, told = client._reader.wake_ups, time.monotonic(), time.time(), low_rate()
    rig.resume()
    report = rig.wait_report()
    rig.wait_sim_time(max(stamp_seconds(event.lock_time) for event in report.events))
    wall, wake_ups = time.monotonic() - began, client._reader.wake_ups - woken
    told = low_rate() - told + sum(1 for sent in list(client.heartbeats_published) if sent >= began_wall)
    stamps = [round(stamp_seconds(s.header.stamp) / TICK) for s in client.states]
    assert stamps == list(range(stamps[0], stamps[-1] + 1))  # every tick, in order
    assert stamps[-1] * TICK >= released_at + 6.0  # the nose gear's whole extension came meanwhile
    # a reader that did not rest would wake for nearly every one of the ~900 states
    allowed = wall / FAST_MODE_READ_INTERVAL + told + 5
    assert wake_ups <= allowed, f"{wake_ups} wake-ups in {wall:.2f} s, {told} low-rate messages"


def test_the_client_takes_a_topics_backlog_in_a_few_wake_ups(ros_domain):
    """A topic whose messages queue (a busy machine, a fast sim) is drained at each wake-up of the client's
    reader: rclpy's executor would serve it one message a wake-up, and it fell behind."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from freefall_common import names
    from freefall_interfaces.msg import GearIndication
    from freefall_rig.client import RigClient

    count = 60
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    client = RigClient(ros_domain, name="backlog_client")
    try:
        node = rclpy.create_node("backlog_monitor", context=context)
        # the monitor's QoS, deep enough that the writer keeps every message until the client has it
        qos = QoSProfile(
            depth=count, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        publisher = node.create_publisher(GearIndication, names.INDICATION, qos)
        client.wait_for(lambda: publisher.get_subscription_count() > 0, 15, "the client matched")
        with client._lock:  # the client's reader blocks in its first hand-over: the messages queue
            for _ in range(count):
                publisher.publish(GearIndication())
            assert publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=10))  # all in the client's queue
            woken = client._reader.wake_ups
        client.wait_for(lambda: len(client.indications) >= count, 15, "every indication taken")
        wake_ups = client._reader.wake_ups - woken
        assert wake_ups <= 3, f"{count} queued messages took {wake_ups} wake-ups"
    finally:
        client.close()
        rclpy.try_shutdown(context=context)


def test_a_clients_wait_ends_when_a_report_or_a_service_answer_comes_not_at_its_next_look(ros_domain, monkeypatch):
    """A wait looks again as soon as the client's reader keeps a message or a service answers; a report ends the
    rest its reader takes after the states. Here the looks are 60 s apart and the rest 30 s: each wait would
    take 20 s (its timeout) or more without both."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    from freefall_common import names
    from freefall_common.ros import LATCHED, TICK_HISTORY_DEPTH
    from freefall_interfaces.msg import ExtensionReport, RigState
    from freefall_rig import client as client_module

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    client = client_module.RigClient(ros_domain, name="news_client", min_interval=30.0)
    executor = SingleThreadedExecutor(context=context)
    spinning = threading.Event()
    spinning.set()
    try:
        node = rclpy.create_node("news_nodes", context=context)
        states = node.create_publisher(RigState, names.RIG_STATE, TICK_HISTORY_DEPTH)
        reports = node.create_publisher(ExtensionReport, names.REPORT, LATCHED)
        node.create_service(Trigger, "news_trigger", lambda _request, response: response)
        executor.add_node(node)
        spinner = threading.Thread(target=lambda: [executor.spin_once(0.05) for _ in iter(spinning.is_set, False)])
        spinner.start()
        client.wait_for(lambda: states.get_subscription_count() and reports.get_subscription_count(), 15, "match")
        client.call(Trigger, "/news_trigger", Trigger.Request(), timeout=15)  # the service matched too
        monkeypatch.setattr(client_module, "WAIT_POLL", 60.0)  # from here on, only news ends a wait soon
        states.publish(RigState())
        client.wait_for(lambda: len(client.states) == 1, 20, "the state")  # the client's reader now rests
        began = time.monotonic()
        reports.publish(ExtensionReport(summary="news"))
        client.wait_for(lambda: client.reports, 20, "the report")
        report_in = time.monotonic() - began
        began = time.monotonic()
        client.call(Trigger, "/news_trigger", Trigger.Request(), timeout=20)
        answer_in = time.monotonic() - began
        assert report_in < 10.0, f"the report was seen {report_in:.1f} s after it was sent"
        assert answer_in < 10.0, f"the service call took {answer_in:.1f} s"
    finally:
        spinning.clear()
        client.close()
        if "spinner" in locals():
            spinner.join()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("mode", ["fast", "realtime"])
def test_a_rig_whose_monitor_refuses_to_start_says_why_and_leaves_no_node(rig_factory, mode):
    """The fast sim starts beside the monitor; when the monitor refuses, the rig says why (the monitor's own
    words, naming the parameter) and stops the sim it started."""
    import psutil

    with pytest.raises(RigError, match="storage"):
        rig_factory(mode, monitor_params={"storage": "zip"})
    nodes = [p for p in psutil.Process().children(recursive=True) if p.name() in ("sim_node", "monitor_node")]
    assert not [p for p in nodes if p.is_running() and p.status() != psutil.STATUS_ZOMBIE], nodes


@pytest.mark.parametrize("mode", ["realtime", "fast"])
def test_the_bag_holds_every_tick_the_sim_made_from_its_first(rig_factory, mode):
    """The sim starts beside the monitor and its first tick waits for it: at each of the sim's diagnostics in the
    bag (published between two ticks), the bag holds one state for every tick the sim had made (its model's time
    over the tick), bar the late ticks a realtime sim caught up without publishing (counted as overruns)."""
    from freefall_common import names
    from freefall_monitor.reading import read_messages

    def ticking(msg) -> dict[str, str] | None:
        """The values of one of the sim's diagnostics published while it ticks (None for any other)."""
        values = {kv.key: kv.value for status in msg.status for kv in status.values}
        return values if float(values.get("sim_time", 0.0)) > 0.0 else None

    rig = rig_factory(mode)
    # two of the sim's diagnostics (1 s of wall time apart) since it ticks
    rig.client.wait_for(lambda: len([d for d in rig.client.diagnostics if ticking(d)]) >= 2, 20, "sim diagnostics")
    bag = rig.bag
    rig.stop()
    stamps, published = [], []  # (the bag's order is its log times': a topic's messages may come before another's)
    for topic, _, msg in read_messages(bag, {names.RIG_STATE, names.DIAGNOSTICS}):
        if topic.endswith(names.RIG_STATE):
            stamps.append(stamp_seconds(msg.header.stamp))
        elif values := ticking(msg):  # not the monitor's diagnostics, nor the sim's before its first tick
            published.append((stamp_seconds(msg.header.stamp), values))
    assert len(published) >= 2
    for stamp, values in published:
        made = round(float(values["sim_time"]) / TICK) - int(values["overruns"])
        assert len([s for s in stamps if s <= stamp]) == made, values


def test_a_fast_rig_keeping_no_state_is_sent_none_and_still_holds_resets_and_commands_as_one_that_does(rig_factory):
    """freefall rig's runner, in fast mode: the sim's state writer has the monitor alone to send each tick to, the
    rig's sim time is one the sim has reached, a reset returns its own tick, flight conditions change only the
    fields given (the others stay as in force, also those of a change still pending), and the calls that read
    states say why they cannot."""
    from freefall_common import names
    from freefall_common.flight import FIELD_NAMES
    from freefall_monitor.reading import read_messages

    with pytest.raises(ValueError, match="keep_states=False in mode 'realtime'"):
        rig_factory("realtime", keep_states=False)
    rig = rig_factory("fast", keep_states=False)
    assert rig.client.node.count_subscribers(names.RIG_STATE) == 1  # the monitor's
    held = rig.hold()
    assert 0.0 < rig.sim_time <= held
    # two changes sent while held: the second keeps the first's field (its message carries every field)
    rig.set_flight_condition(at=held + TICK, true_airspeed=120.0)
    rig.set_flight_condition(at=held + 2 * TICK, roll=0.05)
    rig.release(at=held + 3 * TICK)
    rig.resume()
    report = rig.wait_report()
    assert report.passed, report.summary
    reset_at = rig.reset()  # the sim ran free: held for the reset, then resumed
    rig.wait_sim_time(reset_at + 1.0)
    with pytest.raises(RigError, match="keep_states=False"):
        rig.latest_state()
    with pytest.raises(RigError, match="keep_states=False"):
        rig.wait_phase("nose_gear", "DOWNLOCKED")
    with pytest.raises(RigError, match="keep_states=False"):
        rig.reset(at=reset_at + 2.0)
    bag = rig.bag
    rig.stop()
    states = [msg for _, _, msg in read_messages(bag, {names.RIG_STATE})]
    first, last = states[0].flight_condition, states[-1].flight_condition
    assert (last.true_airspeed, last.roll) == (120.0, 0.05)
    assert all(getattr(last, key) == getattr(first, key) for key in FIELD_NAMES if key not in ("true_airspeed", "roll"))
    after_reset = next(s for s in states if s.reset_count == 1)
    assert stamp_seconds(after_reset.header.stamp) == pytest.approx(reset_at, abs=1e-9)
