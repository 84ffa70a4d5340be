"""The monitor's intake: its recorded topics' messages, taken on a thread of their own, off rclpy's executor.

rclpy's executor rebuilds its wait set from every entity of the node (each subscription and its QoS event
handlers, each publisher's event handlers, the parameter services, the timers) on every wake-up, in Python. At
100 Hz with several messages a tick that cost is most of the monitor's CPU. The intake's subscriptions belong to
a callback group the executor never runs; one thread waits on them alone, in a wait set of their own (the
binding rclpy's own ``wait_for_message`` waits with), and on each wake-up takes every waiting message of every
topic and hands them over in the order they were sent. The executor keeps the timers and the services.

The subscriptions have no QoS event handlers (the executor would wake for their events, and with the
subscription outside its wait set it would wake in a loop): :meth:`Intake.unmatched` tells instead which
topics have a publisher this node discovered but could not match (incompatible QoS).
"""

from __future__ import annotations

import heapq
import threading
from collections.abc import Callable, Sequence

from rclpy.callback_groups import CallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription

from freefall_common.ros import publishers_matched, take_waiting

# Per topic and wake-up, at most this many messages: the other topics get their turn while the node catches up.
TAKE_LIMIT = 100
STOP_POLL_NS = 100_000_000  # how soon the thread sees stop() (ns)

Handler = Callable[[str, bytes, int], None]  # (topic, CDR bytes, source timestamp in ns)


class _NotByTheExecutor(CallbackGroup):
    """A callback group whose entities rclpy's executor never waits on or runs."""

    def can_execute(self, entity: object) -> bool:
        return False

    def beginning_execution(self, entity: object) -> bool:
        return False

    def ending_execution(self, entity: object) -> None:
        pass


class Intake:
    """Raw subscriptions to ``topics`` of ``node``, served by a thread that calls ``handle(topic, data,
    sent_ns)`` for each message, in the order sent (each topic's own order kept), while holding ``lock``."""

    def __init__(
        self, node: Node, topics: Sequence[tuple[str, type]], depth: int, handle: Handler, lock: threading.RLock
    ) -> None:
        self._node, self._handle, self._lock = node, handle, lock
        group = _NotByTheExecutor()
        self._subscriptions: list[tuple[str, Subscription]] = []
        for topic, msg_class in topics:
            subscription = node.create_subscription(
                msg_class,
                topic,
                lambda _data: None,
                depth,
                raw=True,
                callback_group=group,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
            )
            self._subscriptions.append((topic, subscription))
        self.failure: Exception | None = None  # what ended the thread, for the node to raise
        self._running = threading.Event()
        self._thread = threading.Thread(target=self._run, name="freefall-intake", daemon=True)

    def start(self) -> None:
        """Start taking messages."""
        self._running.set()
        self._thread.start()

    def stop(self) -> None:
        """Stop taking messages (returns once the thread is done; the subscriptions stay)."""
        self._running.clear()
        if self._thread.is_alive():
            self._thread.join()

    def _run(self) -> None:
        context = self._node.context
        wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0, context.handle)
        try:
            while self._running.is_set() and context.ok():
                wait_set.clear_entities()
                for _, subscription in self._subscriptions:
                    wait_set.add_subscription(subscription.handle)
                wait_set.wait(STOP_POLL_NS)
                if wait_set.get_ready_entities("subscription"):
                    self._take_all()
        except Exception as err:  # noqa: BLE001 - any failure ends the thread and is raised by check()
            self.failure = err

    def _take_all(self) -> None:
        waiting = []
        for topic, subscription in self._subscriptions:
            taken = take_waiting(subscription, TAKE_LIMIT)
            if taken:
                waiting.append([(info["source_timestamp"], topic, data) for data, info in taken])
        with self._lock:
            for sent_ns, topic, data in heapq.merge(*waiting, key=lambda message: message[0]):
                self._handle(topic, data, sent_ns)  # type: ignore[arg-type]  # raw subscriptions give bytes

    def unmatched(self) -> dict[str, tuple[int, int]]:
        """Topics with a publisher discovered but not matched: topic -> (publishers discovered, matched)."""
        found = {}
        for _, subscription in self._subscriptions:
            discovered, matched = publishers_matched(self._node, subscription)
            if matched < discovered:
                found[subscription.topic_name] = (discovered, matched)
        return found

    def check(self) -> None:
        """Raise, in the caller's thread, the exception that ended the intake's thread (if one did)."""
        if self.failure is not None:
            raise RuntimeError("the monitor's intake thread failed") from self.failure
