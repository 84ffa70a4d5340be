"""``freefall bag play``: a recording published back onto its topics with its original timing.

As ``ros2 bag play`` does: every message goes out as its recorded CDR bytes (no decoding) on its recorded topic,
with the QoS the recording's metadata gives for it (a transient-local report stays transient-local), at its
log time scaled by ``rate``. ``--clock`` publishes ``/clock`` from the recording's time (for nodes on sim time),
``--start`` skips the first seconds, ``--loop`` starts over at the end.
"""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import yaml
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from freefall_common import names
from freefall_common.ros import subscribers_matched
from freefall_monitor.bag import METADATA
from freefall_monitor.reading import RawMessage, Scan, messages

DEFAULT_DEPTH = 100  # keep-last depth of the player's publishers (a slow subscriber keeps up through bursts)
CLOCK_PERIOD = 0.01  # s of recorded time between /clock messages with --clock
DISCOVERY_WAIT = 5.0  # s of wall time at most, by default, for subscribers to match before the first message
DRAIN_WAIT = 0.5  # s after the last message before the publishers go (late or slow subscribers get it)
DISCOVERY_GRACE = 0.25  # s more once every publisher is matched (a subscriber not yet discovered may be a moment later)


class PlayError(ValueError):
    """A recording or option that cannot be played (the message says which and why)."""


def message_class(msgtype: str) -> type:
    """The rclpy class of a ROS type name (``sensor_msgs/msg/JointState``)."""
    package, _, name = msgtype.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        raise PlayError(f"type {msgtype}: not installed here, so it cannot be published") from None


def recorded_qos(bag: Path) -> dict[str, QoSProfile]:
    """Each topic's publisher QoS as the recording's metadata offers it (reliability, durability, depth)."""
    path = Path(bag) / METADATA
    if not path.exists():
        return {}
    info = yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
    profiles = {}
    for entry in info.get("topics_with_message_count", []):
        meta = entry["topic_metadata"]
        offered = meta.get("offered_qos_profiles") or []
        if isinstance(offered, str):  # older rosbag2 wrote the list as a YAML string
            offered = yaml.safe_load(offered) or []
        if not offered:
            continue
        first = offered[0]
        profiles[meta["name"]] = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=max(int(first.get("depth") or 0), DEFAULT_DEPTH),
            reliability=ReliabilityPolicy.BEST_EFFORT
            if first.get("reliability") == "best_effort"
            else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if first.get("durability") == "transient_local"
            else DurabilityPolicy.VOLATILE,
        )
    return profiles


def load_messages(bag: Path, topics: Sequence[str] = (), start: float = 0.0) -> tuple[list[RawMessage], Scan]:
    """The recording's messages to play (``topics``: absolute or relative names, empty = all; from ``start`` s
    after the first message), in log-time order, with what was damaged."""
    scan = Scan("", [])
    wanted = set(topics) if topics else None
    found = list(messages(bag, wanted, scan))
    if not found:
        raise PlayError(f"{bag}: no messages" + (f" on {', '.join(topics)}" if topics else ""))
    origin = found[0].log_time_ns
    return [m for m in found if m.log_time_ns - origin >= start * 1e9], scan


class BagPlayer:
    """Publishes recorded messages from ``node`` with their recorded spacing divided by ``rate``."""

    def __init__(self, node: Node, bag: Path, found: list[RawMessage], rate: float, clock: bool) -> None:
        if not 0.01 <= rate <= 1000.0:
            raise PlayError(f"--rate {rate:g}: allowed [0.01, 1000]")
        self.node, self.found, self.rate = node, found, rate
        qos = recorded_qos(bag)
        self.publishers = {}
        for topic, msgtype in {m.topic: m.msgtype for m in found}.items():
            if clock and topic == "/" + names.CLOCK:
                continue  # /clock comes from the player itself
            profile = qos.get(topic, QoSProfile(depth=DEFAULT_DEPTH))
            self.publishers[topic] = node.create_publisher(message_class(msgtype), topic, profile)
        self.clock = node.create_publisher(Clock, "/" + names.CLOCK, DEFAULT_DEPTH) if clock else None

    def wait_for_subscribers(self, stop: threading.Event, timeout: float = DISCOVERY_WAIT) -> list[str]:
        """Wait (at most ``timeout`` s) until every publisher has a subscriber and is matched to every subscriber
        discovered on its topic, so the first messages are not published before they can be received (DDS drops
        what a volatile reader was not matched for). Returns the topics still unmatched when the wait ended."""
        publishers = [*self.publishers.values(), *([self.clock] if self.clock is not None else [])]
        deadline = time.monotonic() + timeout
        while not stop.is_set():
            unmatched = [p.topic_name for p in publishers if not subscribers_matched(self.node, p)]
            if not unmatched:
                stop.wait(DISCOVERY_GRACE)
                return []
            if time.monotonic() >= deadline:
                return unmatched
            stop.wait(0.02)
        return []

    def play_once(self, stop: threading.Event) -> int:
        """One pass over the messages; returns how many went out (fewer when ``stop`` is set)."""
        origin_ns = self.found[0].log_time_ns
        began = time.monotonic()
        next_clock = 0.0
        sent = 0
        for message in self.found:
            recorded = (message.log_time_ns - origin_ns) * 1e-9
            if self.clock is not None:
                while next_clock <= recorded:  # /clock at its own pace across gaps in the recording
                    self._wait_until(began + next_clock / self.rate, stop)
                    self._publish_clock(origin_ns + round(next_clock * 1e9))
                    next_clock += CLOCK_PERIOD
            self._wait_until(began + recorded / self.rate, stop)
            if stop.is_set():
                break
            publisher = self.publishers.get(message.topic)
            if publisher is not None:
                publisher.publish(message.data)
                sent += 1
        return sent

    def _publish_clock(self, stamp_ns: int) -> None:
        assert self.clock is not None
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
        self.clock.publish(msg)

    @staticmethod
    def _wait_until(deadline: float, stop: threading.Event) -> None:
        while not stop.is_set() and (left := deadline - time.monotonic()) > 0:
            stop.wait(left)
