"""The monitor's intake: every message of its topics, in the order sent across topics, off the executor."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from freefall_common.reader import TAKE_LIMIT, Batch, Reader, _Periodic
from freefall_monitor.intake import Intake
from freefall_rig.launching import lease_domain

TOPICS = [("intake_a", String), ("intake_b", String)]


@pytest.fixture
def nodes() -> Iterator[tuple[Node, Node]]:
    """A listener node and a talker node, each in a context of its own on a leased domain."""
    with lease_domain() as lease:
        contexts, made = [], []
        for name in ("listener", "talker"):
            context = rclpy.Context()
            rclpy.init(context=context, domain_id=lease.domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
            contexts.append(context)
            made.append(rclpy.create_node(name, context=context))
        yield made[0], made[1]
        for node, context in zip(made, contexts):
            node.destroy_node()
            context.try_shutdown()


def wait_until(done: Callable[[], bool], what: str, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not done():
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        time.sleep(0.01)


def intake_of_both_topics(nodes: tuple[Node, Node]) -> tuple[Intake, Callable[[list], None], list]:
    """An intake of TOPICS on the listener, noting ``(topic, text)`` of each message it hands over; a function
    that sends ``(topic, text)`` pairs from the talker and returns once they are in the listener's readers
    (reliable: acknowledged); the list of what was handed over."""
    listener, talker = nodes
    received: list[tuple[str, str]] = []
    intake = Intake(
        listener,
        TOPICS,
        1000,
        lambda topic, data, _: received.append((topic, deserialize_message(data, String).data)),
        threading.RLock(),
    )
    publishers = {topic: talker.create_publisher(String, topic, 1000) for topic, _ in TOPICS}
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), "match")

    def send(sent: list[tuple[str, str]]) -> None:
        for topic, text in sent:
            publishers[topic].publish(String(data=text))
        for publisher in publishers.values():
            assert publisher.wait_for_all_acked(Duration(seconds=10))

    return intake, send, received


def test_messages_waiting_on_several_topics_are_handed_over_in_the_order_they_were_sent(nodes):
    intake, send, received = intake_of_both_topics(nodes)
    # sent before the intake runs, so that one wake-up finds them all waiting: a, b, b, a, b, a, ...
    sent = [(TOPICS[(k * k) % 3 % 2][0], str(k)) for k in range(2 * TAKE_LIMIT // 3)]
    send(sent)
    intake.start()
    try:
        wait_until(lambda: len(received) >= len(sent), "messages")
    finally:
        intake.stop()
    assert received == sent


def test_a_stopped_intake_drains_what_its_readers_received_and_did_not_take(nodes):
    """The monitor, stopped behind a fast sim: what reached its readers is still judged and recorded, in order."""
    intake, send, received = intake_of_both_topics(nodes)
    intake.start()
    intake.stop()  # stopped before anything came
    sent = [(TOPICS[k % 2][0], str(k)) for k in range(50)]
    send(sent)
    assert received == []
    assert intake.drain() == len(sent)
    assert received == sent
    assert intake.drain() == 0  # each message once


def publish_every(publisher, period: float, count: int) -> threading.Thread:
    """Publish ``count`` numbered Strings, one every ``period`` s, on a thread of their own (started)."""

    def run() -> None:
        for k in range(count):
            publisher.publish(String(data=str(k)))
            time.sleep(period)

    thread = threading.Thread(target=run)
    thread.start()
    return thread


def resting_intake(nodes: tuple[Node, Node], min_interval: float) -> tuple[Intake, Publisher, list[str]]:
    """An intake of the first topic that rests ``min_interval`` s, a publisher matched to it, and the list of
    the texts the intake hands over."""
    listener, talker = nodes
    received: list[str] = []
    intake = Intake(
        listener,
        TOPICS[:1],
        1000,
        lambda _topic, data, _sent: received.append(deserialize_message(data, String).data),
        threading.RLock(),
        min_interval=min_interval,
    )
    publisher = talker.create_publisher(String, TOPICS[0][0], 1000)
    wait_until(lambda: publisher.get_subscription_count(), "match")
    return intake, publisher, received


def test_an_intake_that_rests_takes_a_steady_stream_in_few_wake_ups_and_keeps_its_periodic_times(nodes):
    intake, publisher, received = resting_intake(nodes, 0.1)
    periodic: list[float] = []
    intake.every(0.02, lambda: periodic.append(time.monotonic()))
    intake.start()
    try:
        sender = publish_every(publisher, 0.005, 100)  # 0.5 s or more of messages, 200 a second
        sender.join()
        wait_until(lambda: len(received) == 100, "every message")
    finally:
        intake.stop()
    assert received == [str(k) for k in range(100)]
    sent_for = periodic[-1] - periodic[0]
    assert intake.wake_ups <= sent_for / 0.1 + 3, f"{intake.wake_ups} wake-ups in {sent_for:.2f} s"
    # the periodic work ran on its own times while the intake rested (at 10 Hz it would have run once a rest)
    assert len(periodic) >= 0.5 * sent_for / 0.02, f"{len(periodic)} periodic runs in {sent_for:.2f} s"


def test_an_intake_that_rests_does_not_rest_while_behind_and_stops_in_the_middle_of_a_rest(nodes):
    intake, publisher, received = resting_intake(nodes, 30.0)
    backlog = 3 * TAKE_LIMIT - 1  # three wake-ups' worth, queued before the intake runs; it rests after the third
    for k in range(backlog):
        publisher.publish(String(data=str(k)))
    assert publisher.wait_for_all_acked(Duration(seconds=10))
    intake.start()
    try:
        wait_until(lambda: len(received) == backlog, "the backlog taken without a rest", timeout=10.0)
    finally:
        began = time.monotonic()
        intake.stop()  # the intake now rests 30 s after its last wake-up
        stopped_in = time.monotonic() - began
    assert received == [str(k) for k in range(backlog)]
    assert stopped_in < 5.0, f"stop() took {stopped_in:.1f} s"


def test_a_topic_read_with_no_limit_hands_its_whole_backlog_over_in_one_wake_up(nodes):
    """The rig's client reads the states so: the newest state it holds is the newest received, however far its
    reader fell behind (the other topic still gives TAKE_LIMIT a wake-up)."""
    listener, talker = nodes
    batches: list[dict[str, list[str]]] = []

    def keep(batch: Batch) -> None:
        batches.append({topic: [deserialize_message(data, String).data for data, _ in taken] for topic, taken in batch})

    reader = Reader(listener, keep)
    (unlimited, _), (limited, _) = TOPICS
    reader.subscribe(String, unlimited, 1000, raw=True, limit=None)
    reader.subscribe(String, limited, 1000, raw=True)
    publishers = {topic: talker.create_publisher(String, topic, 1000) for topic, _ in TOPICS}
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), "match")
    backlog = 3 * TAKE_LIMIT + 7
    for k in range(backlog):
        for publisher in publishers.values():
            publisher.publish(String(data=str(k)))
    for publisher in publishers.values():
        assert publisher.wait_for_all_acked(Duration(seconds=10))
    reader.start()
    try:
        wait_until(lambda: sum(len(b.get(limited, [])) for b in batches) == backlog, "the limited topic's backlog")
    finally:
        reader.stop()
    assert batches[0][unlimited] == [str(k) for k in range(backlog)]
    assert batches[0][limited] == [str(k) for k in range(TAKE_LIMIT)]
    assert all(unlimited not in b for b in batches[1:])


def test_a_message_of_an_unbatched_topic_ends_a_rest_at_once_and_a_stop_still_does(nodes):
    """The rig's client reads reports so: a wait for one is not held by a rest taken for the states."""
    listener, talker = nodes
    texts: list[tuple[str, str]] = []

    def keep(batch: Batch) -> None:
        texts.extend((topic, deserialize_message(data, String).data) for topic, taken in batch for data, _ in taken)

    reader = Reader(listener, keep, min_interval=30.0)  # each wake-up that takes a message rests 30 s after
    (batched, _), (unbatched, _) = TOPICS
    reader.subscribe(String, batched, 10, raw=True)
    reader.subscribe(String, unbatched, 10, raw=True, batched=False)
    publishers = {topic: talker.create_publisher(String, topic, 10) for topic, _ in TOPICS}
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), "match")
    reader.start()
    try:
        publishers[batched].publish(String(data="first"))
        wait_until(lambda: texts, "the first message")  # the reader now rests
        publishers[unbatched].publish(String(data="report"))
        wait_until(lambda: len(texts) == 2, "the unbatched message within the rest", timeout=10.0)
    finally:
        began = time.monotonic()
        reader.stop()  # in the rest that followed the second wake-up
        stopped_in = time.monotonic() - began
    assert texts == [(batched, "first"), (unbatched, "report")]
    assert reader.wake_ups == 2
    assert stopped_in < 5.0, f"stop() took {stopped_in:.1f} s"


def test_a_topic_unsubscribed_from_a_running_reader_is_sent_nothing_more_and_the_others_go_on(nodes):
    """The rig's client drops its state reader so, once it has the first state: the sim's writer then has no
    reader in this process to send each tick to."""
    listener, talker = nodes
    texts: list[tuple[str, str]] = []

    def keep(batch: Batch) -> None:
        texts.extend((topic, deserialize_message(data, String).data) for topic, taken in batch for data, _ in taken)

    reader = Reader(listener, keep)
    (dropped, _), (kept, _) = TOPICS
    reader.subscribe(String, dropped, 10, raw=True)
    reader.subscribe(String, kept, 10, raw=True)
    publishers = {topic: talker.create_publisher(String, topic, 10) for topic, _ in TOPICS}
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), "match")
    reader.start()
    try:
        publishers[dropped].publish(String(data="before"))
        wait_until(lambda: texts, "the message before the drop")
        done = reader.unsubscribe(dropped)
        wait_until(done.is_set, "the drop")  # on the reader's thread, before its next wait
        wait_until(lambda: publishers[dropped].get_subscription_count() == 0, "the writer to lose its reader")
        publishers[dropped].publish(String(data="after"))
        publishers[kept].publish(String(data="still"))
        wait_until(lambda: len(texts) == 2, "the other topic's message")
        time.sleep(0.2)
    finally:
        reader.stop()
    assert texts == [(dropped, "before"), (kept, "still")]


def test_periodic_work_runs_on_the_intakes_thread_under_its_lock_with_no_message_coming(nodes):
    listener, _ = nodes
    lock = threading.RLock()
    runs: list[tuple[str, bool]] = []  # (thread, whether another thread could take the lock meanwhile)

    def tick() -> None:
        others = threading.Thread(target=lambda: runs.append(("probe", lock.acquire(blocking=False))))
        others.start()
        others.join()
        runs.append((threading.current_thread().name, False))

    intake = Intake(listener, TOPICS, 10, lambda *_: None, lock)
    intake.every(0.02, tick)
    intake.start()
    try:
        wait_until(lambda: len(runs) >= 6, "three periodic runs")
    finally:
        intake.stop()
    assert {name for name, _ in runs} == {"freefall-intake", "probe"}
    assert not any(taken for _, taken in runs)  # the lock was held for each run


def test_a_periodic_task_missed_periods_are_not_made_up():
    calls: list[int] = []
    task = _Periodic(period_ns=10, callback=lambda: calls.append(len(calls)), due_ns=100)
    for now in (99, 100, 105, 135, 139, 140):
        task.run_if_due(now)
    assert len(calls) == 3  # at 100, at 135 (once for the periods 110-130 it slept through), at 140
    assert task.due_ns == 150


def test_a_publisher_with_incompatible_qos_is_named_and_a_compatible_one_is_not(nodes):
    listener, talker = nodes
    intake = Intake(listener, TOPICS, 10, lambda *_: None, threading.RLock())
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)  # the intake asks for reliable
    talker.create_publisher(String, "intake_a", best_effort)
    good = talker.create_publisher(String, "intake_b", 10)
    wait_until(lambda: good.get_subscription_count() and intake.unmatched(), "discovery")
    assert intake.unmatched() == {"/intake_a": (1, 0)}


def test_a_failure_in_the_handler_is_raised_in_the_nodes_thread(nodes):
    listener, talker = nodes

    def handle(topic: str, data: bytes, sent_ns: int) -> None:
        raise ValueError(f"cannot handle {topic}")

    told: list[str] = []  # the owner is told, on the intake's thread
    intake = Intake(
        listener, TOPICS, 10, handle, threading.RLock(), on_failure=lambda: told.append(threading.current_thread().name)
    )
    publisher = talker.create_publisher(String, "intake_a", 10)
    wait_until(lambda: publisher.get_subscription_count(), "match")
    intake.start()
    try:
        intake.check()  # nothing has failed yet
        publisher.publish(String(data="x"))
        wait_until(lambda: told, "the owner told of the failure")
        with pytest.raises(RuntimeError, match="intake") as raised:
            intake.check()
        assert isinstance(raised.value.__cause__, ValueError)
        assert told == ["freefall-intake"]
    finally:
        intake.stop()


def test_the_monitor_names_a_recorded_topic_whose_publisher_it_cannot_match(in_process, ros_domain):
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.parameter import Parameter

    from freefall_common import names
    from freefall_interfaces.msg import ReleaseCommand
    from freefall_monitor.monitor_node import MonitorNode
    from freefall_rig.client import RigClient

    in_process(lambda context: MonitorNode(context=context, parameter_overrides=[Parameter("record", value=False)]))
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    talker = rclpy.create_node("best_effort_talker", context=context)
    talker.create_publisher(
        ReleaseCommand, names.CMD_RELEASE, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    client = RigClient(ros_domain, listener=names.MONITOR_NODE)

    def recording_statuses() -> list:
        return [s for d in client.diagnostics for s in d.status if s.name == f"{names.MONITOR_NODE}: recording"]

    try:
        wait_until(lambda: any(s.level == DiagnosticStatus.WARN for s in recording_statuses()), "warning", 20.0)
        warned = next(s for s in recording_statuses() if s.level == DiagnosticStatus.WARN)
        assert (
            "incompatible QoS" in warned.message and "/freefall/cmd/release from 1 of 2" in warned.message
        )  # the client's own is matched
    finally:
        client.close()
        talker.destroy_node()
        context.try_shutdown()
