"""The monitor's intake: its recorded topics' messages, raw, handed over in the order they were sent.

A :class:`~freefall_common.reader.Reader` takes them, on a thread of its own, off rclpy's executor (at 100 Hz
with several messages a tick, the executor's wake-ups were most of the monitor's CPU); the executor keeps the
timers and the services.
"""

from __future__ import annotations

import heapq
import threading
from collections.abc import Callable, Sequence

from rclpy.node import Node

from freefall_common.reader import Batch, Reader

Handler = Callable[[str, bytes, int], None]  # (topic, CDR bytes, source timestamp in ns)


class Intake(Reader):
    """Raw subscriptions to ``topics`` of ``node``, served by a thread that calls ``handle(topic, data,
    sent_ns)`` for each message, in the order sent (each topic's own order kept), while holding ``lock``; its
    periodic work holds it too. ``min_interval``: as :class:`Reader`'s."""

    def __init__(
        self,
        node: Node,
        topics: Sequence[tuple[str, type]],
        depth: int,
        handle: Handler,
        lock: threading.RLock,
        on_failure: Callable[[], None] | None = None,
        min_interval: float = 0.0,
    ) -> None:
        super().__init__(
            node, self._hand_over, name="freefall-intake", on_failure=on_failure, min_interval=min_interval
        )
        self._message_handler, self._lock = handle, lock
        for topic, msg_class in topics:
            self.subscribe(msg_class, topic, depth, raw=True)

    def every(self, period: float, callback: Callable[[], None]) -> None:
        """As :meth:`Reader.every`, the callback run while holding the lock."""

        def locked() -> None:
            with self._lock:
                callback()

        super().every(period, locked)

    def _hand_over(self, batch: Batch) -> None:
        waiting = [[(info["source_timestamp"], topic, data) for data, info in taken] for topic, taken in batch]
        with self._lock:
            for sent_ns, topic, data in heapq.merge(*waiting, key=lambda message: message[0]):
                self._message_handler(topic, data, sent_ns)  # type: ignore[arg-type]  # raw subscriptions give bytes
