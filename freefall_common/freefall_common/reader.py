"""Subscriptions served off rclpy's executor: a thread of their own, waiting on a wait set of their own.

rclpy's executor rebuilds its wait set from every entity of its nodes (each subscription and its QoS event
handlers, each publisher's event handlers, the services, the timers) on every wake-up, in Python: 0.1-0.2 ms,
paid once a message by a topic that comes at a fast sim's tick rate (1-3 kHz). A :class:`Reader`'s
subscriptions belong to a callback group the executor never runs; one thread waits on them alone (the binding
rclpy's own ``wait_for_message`` waits with) and on each wake-up takes every waiting message of every topic, up to
:data:`TAKE_LIMIT` a topic (each one, for a topic subscribed with no limit), and hands them over in one batch.
The same thread can run periodic work (:meth:`Reader.every`): a wake-up of a thread that wakes for the
messages anyway costs less than one of the executor, which rebuilds its wait set in Python each time (0.2-0.7
ms of CPU; the monitor's 10 Hz timers were 2 % of a core).

A wake-up costs 0.1-0.2 ms of CPU whatever it takes: after a few milliseconds asleep, rclpy, rcl and Fast DDS
run from cold caches (one raw take costs 90-120 us after a 2 ms sleep, 8 us back to back). A reader that need
not answer at once can rest ``min_interval`` s from one wake-up to the next and take what came meanwhile in one
batch; it does not rest while it is behind (a topic gave :data:`TAKE_LIMIT` messages), and a message of a topic
subscribed with ``batched=False`` (a rare one that someone waits for: a report) ends the rest at once.

The subscriptions have no QoS event handlers (the executor would wake for their events, and with the
subscription outside its wait set it would wake in a loop): :meth:`Reader.unmatched` tells instead which
topics have a publisher this node discovered but could not match (incompatible QoS).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

from freefall_common.ros import publishers_matched, take_waiting
from freefall_common.threads import NamedThread

# Per topic and wake-up, at most this many messages: the other topics get their turn while the reader catches up.
TAKE_LIMIT = 100
STOP_POLL_NS = 100_000_000  # how soon the thread sees stop() (ns)

Taken = list[tuple[object, dict[str, int]]]  # (message, or CDR bytes when raw; its info) oldest first
Batch = list[tuple[str, Taken]]  # (topic as subscribed, what was taken) for each topic with a message waiting


class _NotByTheExecutor(CallbackGroup):
    """A callback group whose entities rclpy's executor never waits on or runs."""

    def can_execute(self, entity: object) -> bool:
        return False

    def beginning_execution(self, entity: object) -> bool:
        return False

    def ending_execution(self, entity: object) -> None:
        pass


@dataclass
class _Periodic:
    """A callback run every ``period_ns`` (monotonic clock) by a reader's thread."""

    period_ns: int
    callback: Callable[[], None]
    due_ns: int = 0

    def run_if_due(self, now_ns: int) -> None:
        """Run the callback if it is due; the next time is the first period boundary after ``now_ns``."""
        if now_ns >= self.due_ns:
            self.callback()
            self.due_ns += self.period_ns * ((now_ns - self.due_ns) // self.period_ns + 1)


class Reader:
    """Subscriptions of ``node`` whose messages a thread of their own takes, calling ``handle(batch)`` once a
    wake-up with everything that waited (a :data:`Batch`)."""

    def __init__(
        self,
        node: Node,
        handle: Callable[[Batch], None],
        name: str = "freefall-reader",
        on_failure: Callable[[], None] | None = None,
        min_interval: float = 0.0,
    ) -> None:
        """``on_failure``: called on the reader's thread when it ends with an exception (the owner then raises it
        with :meth:`check`, e.g. by triggering a guard condition of its executor). ``min_interval``: at least this
        long (s) from one wake-up that found messages to the next, unless behind; the periodic work keeps its
        times meanwhile."""
        self._node, self._handle, self._on_failure = node, handle, on_failure
        self._min_interval_ns = round(min_interval * 1e9)
        self._group = _NotByTheExecutor()
        self._subscriptions: list[tuple[str, Subscription, int | None]] = []  # (topic, subscription, take limit)
        self._unbatched: list[Subscription] = []  # whose messages end a rest
        self._periodic: list[_Periodic] = []
        self._dropping: dict[str, threading.Event] = {}  # topics to stop reading, each set once dropped
        self.failure: Exception | None = None  # what ended the thread, for the owner to raise
        self.wake_ups = 0  # wake-ups that found a message
        self._running = threading.Event()
        self._stopping = threading.Event()  # set by stop(): ends a rest at once
        self._thread = NamedThread(target=self._run, name=name, daemon=True)

    def subscribe(
        self,
        msg_class: type,
        topic: str,
        qos: QoSProfile | int,
        raw: bool = False,
        limit: int | None = TAKE_LIMIT,
        batched: bool = True,
    ) -> None:
        """Subscribe to ``topic`` (before :meth:`start`); ``raw``: hand over CDR bytes, not messages; ``limit``:
        at most this many messages a wake-up (None: every one waiting, so that the newest taken is the newest
        received, however far the thread fell behind); ``batched``: its messages wait out a rest (min_interval),
        else one ends it."""
        subscription = self._node.create_subscription(
            msg_class,
            topic,
            lambda _message: None,
            qos,
            raw=raw,
            callback_group=self._group,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        )
        self._subscriptions.append((topic, subscription, limit))
        if not batched:
            self._unbatched.append(subscription)

    def unsubscribe(self, topic: str) -> threading.Event:
        """Stop reading ``topic``: its subscription is destroyed on the reader's thread before its next wait (at
        once when the thread does not run), so that its publishers send this process nothing more; the event
        returned is set then."""
        dropped = self._dropping.setdefault(topic, threading.Event())
        if not self._thread.is_alive():
            self._drop()
        return dropped

    def _drop(self) -> None:
        """Destroy the subscriptions :meth:`unsubscribe` asked to drop, and say so."""
        for topic, dropped in list(self._dropping.items()):
            for entry in [e for e in self._subscriptions if e[0] == topic]:
                self._subscriptions.remove(entry)
                if entry[1] in self._unbatched:
                    self._unbatched.remove(entry[1])
                self._node.destroy_subscription(entry[1])
            del self._dropping[topic]
            dropped.set()

    def every(self, period: float, callback: Callable[[], None]) -> None:
        """Call ``callback`` on the reader's thread every ``period`` s of the monotonic clock (before :meth:`start`),
        between batches; a period missed is not made up, as with rclpy's timers."""
        self._periodic.append(_Periodic(round(period * 1e9), callback))

    def start(self) -> None:
        """Start taking messages."""
        self._running.set()
        self._thread.start()

    def stop(self) -> None:
        """Stop taking messages (returns once the thread is done; the subscriptions stay)."""
        self._running.clear()
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join()

    def drain(self) -> int:
        """Once stopped: hand over, in one batch, every message still waiting (received and not yet taken when
        the thread stopped); returns how many."""
        assert not self._thread.is_alive(), "drain() after stop()"
        batch = [
            (topic, taken)
            for topic, subscription, _ in self._subscriptions
            if (taken := take_waiting(subscription, None))
        ]
        if batch:
            self._handle(batch)
        return sum(len(taken) for _, taken in batch)

    def _run(self) -> None:
        context = self._node.context
        wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0, context.handle)
        rest_wait_set = _rclpy.WaitSet(len(self._unbatched), 0, 0, 0, 0, 0, context.handle)
        for task in self._periodic:
            task.due_ns = time.monotonic_ns() + task.period_ns
        try:
            while self._running.is_set() and context.ok():
                if self._dropping:
                    self._drop()
                wait_set.clear_entities()
                for _, subscription, _ in self._subscriptions:
                    wait_set.add_subscription(subscription.handle)
                wait_set.wait(self._wait_ns())
                if wait_set.get_ready_entities("subscription"):
                    woke_ns = time.monotonic_ns()
                    self.wake_ups += 1
                    behind = False  # a topic gave its limit: more may wait
                    batch = []
                    for topic, subscription, limit in self._subscriptions:
                        if taken := take_waiting(subscription, limit):
                            batch.append((topic, taken))
                            behind = behind or len(taken) == limit
                    if batch:
                        self._handle(batch)
                    if self._min_interval_ns and not behind:
                        self._rest(woke_ns + self._min_interval_ns, rest_wait_set)
                self._run_due()
        except Exception as err:  # noqa: BLE001 - any failure ends the thread and is raised by check()
            self.failure = err
            if self._on_failure is not None:
                self._on_failure()

    def _run_due(self) -> None:
        """Run the periodic tasks that are due."""
        for task in self._periodic:
            task.run_if_due(time.monotonic_ns())

    def _rest(self, until_ns: int, wait_set: Any) -> None:
        """Sleep until ``until_ns`` (monotonic clock, ns), stop() or a message of an unbatched topic (waited for on
        ``wait_set``), running the periodic tasks that fall due."""
        while (now_ns := time.monotonic_ns()) < until_ns:
            due_ns = min([until_ns] + [task.due_ns for task in self._periodic])
            if self._unbatched:
                # a stop is seen within STOP_POLL_NS, as in the thread's waits for messages
                timeout_ns = max(0, min(due_ns - now_ns, STOP_POLL_NS))
                if self._message_ends_rest(wait_set, timeout_ns) or self._stopping.is_set():
                    return
            elif self._stopping.wait(max(0, due_ns - now_ns) / 1e9):
                return
            self._run_due()

    def _message_ends_rest(self, wait_set: Any, timeout_ns: int) -> bool:
        """Wait up to ``timeout_ns`` on ``wait_set`` for a message of an unbatched topic; whether one came."""
        wait_set.clear_entities()
        for subscription in self._unbatched:
            wait_set.add_subscription(subscription.handle)
        wait_set.wait(timeout_ns)
        return bool(wait_set.get_ready_entities("subscription"))

    def _wait_ns(self) -> int:
        """How long the next wait may last (ns): until the next periodic task is due, at most STOP_POLL_NS."""
        now = time.monotonic_ns()
        return max(0, min([STOP_POLL_NS] + [task.due_ns - now for task in self._periodic]))

    def unmatched(self) -> dict[str, tuple[int, int]]:
        """Topics with a publisher discovered but not matched: topic -> (publishers discovered, matched)."""
        found = {}
        for _, subscription, _ in self._subscriptions:
            discovered, matched = publishers_matched(self._node, subscription)
            if matched < discovered:
                found[subscription.topic_name] = (discovered, matched)
        return found

    def check(self) -> None:
        """Raise, in the caller's thread, the exception that ended the reader's thread (if one did)."""
        if self.failure is not None:
            raise RuntimeError(f"the reader thread {self._thread.name} failed") from self.failure
