"""The transport floor of the fast-mode figures of ``freefall bench``: what rclpy and Fast DDS alone let a fast
sim tick on this machine.

A bare publisher sends, back to back, what ``freefall_sim`` publishes each fast-mode tick (``/clock``,
``/freefall/state``, ``/joint_states``, and the gear markers at their rate), as bytes encoded once beforehand
from a real state: no model, no message building, no encoding. Bare readers, each a process of its own as the
monitor and the rig's client are, take every message raw and drop it. The publisher waits until every reader
has acknowledged every message, and prints the ticks it sent per second of wall time.

Run as ``python -m freefall_cli.transport_floor read`` (until SIGINT/SIGTERM) and
``python -m freefall_cli.transport_floor publish TICKS READERS`` on the bench's private domain.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from freefall_common import names
from freefall_common.reader import Batch, Reader
from freefall_common.ros import TICK_HISTORY_DEPTH, run_node, time_msg
from freefall_interfaces.msg import RigState

TICK_TOPICS = {
    names.CLOCK: Clock,
    names.RIG_STATE: RigState,
    names.JOINT_STATES: JointState,
    names.MARKERS: MarkerArray,
}
TICK_PERIOD = 0.01  # s, the sim's default tick
READER_NODE = "freefall_bench_floor_reader"
MATCH_TIMEOUT = 30.0  # s of wall time for the readers to be matched, and again to acknowledge the last tick


class FloorReader(Node):
    """Takes every message of the tick topics raw, off the executor (as the monitor's intake does), and drops it."""

    def __init__(self) -> None:
        super().__init__(READER_NODE)
        self._reader = Reader(self, self._drop, name="freefall-floor-reader")
        for topic, msg_class in TICK_TOPICS.items():
            self._reader.subscribe(msg_class, topic, TICK_HISTORY_DEPTH, raw=True)
        self._reader.start()

    def _drop(self, batch: Batch) -> None:
        pass

    def destroy_node(self) -> None:
        """Stop the reader's thread, then destroy the node."""
        self._reader.stop()
        super().destroy_node()


def tick_payloads() -> tuple[dict[str, bytes], int]:
    """Each tick topic's CDR bytes, encoded from the nominal rig's first state, and how many ticks apart the sim
    draws the gear markers at the default tick."""
    from freefall_sim.messages import MARKER_RATE, GearDrawing, JointStates, RigStates, SimClock
    from freefall_sim.model import load_parameters
    from freefall_sim.rig_core import RigCore

    core = RigCore(load_parameters(None), TICK_PERIOD)
    core.tick()
    outputs, stamp = core.outputs(), time_msg(core.time)
    payloads = {
        names.CLOCK: SimClock().encode(stamp),
        names.RIG_STATE: RigStates("0" * 32).encode(core, outputs, stamp, {}),
        names.JOINT_STATES: JointStates().encode(stamp, outputs),
        names.MARKERS: GearDrawing().encode(core, outputs, stamp),
    }
    return payloads, math.ceil(1.0 / (MARKER_RATE * TICK_PERIOD))


def publish(ticks: int, readers: int) -> dict:
    """Send ``ticks`` ticks to ``readers`` matched readers; the ticks per second until all were acknowledged."""
    import rclpy

    payloads, marker_every = tick_payloads()
    rclpy.init(signal_handler_options=rclpy.SignalHandlerOptions.NO)
    node = rclpy.create_node("freefall_bench_floor_publisher", start_parameter_services=False)
    try:
        publishers = {
            topic: node.create_publisher(msg_class, topic, TICK_HISTORY_DEPTH)
            for topic, msg_class in TICK_TOPICS.items()
        }
        deadline = time.monotonic() + MATCH_TIMEOUT
        while min(p.get_subscription_count() for p in publishers.values()) < readers:
            if time.monotonic() > deadline:
                raise TimeoutError(f"fewer than {readers} reader(s) matched within {MATCH_TIMEOUT:g} s")
            time.sleep(0.05)
        time.sleep(0.5)  # the readers match the publishers too
        clock, state, joints, markers = (publishers[t] for t in TICK_TOPICS)
        data = [payloads[t] for t in TICK_TOPICS]
        began = time.monotonic()
        for tick in range(ticks):
            clock.publish(data[0])
            state.publish(data[1])
            joints.publish(data[2])
            if tick % marker_every == 0:
                markers.publish(data[3])
            os.sched_yield()  # as the sim's fast loop does between ticks
        acked = all(p.wait_for_all_acked(Duration(seconds=MATCH_TIMEOUT)) for p in publishers.values())
        wall = time.monotonic() - began
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return {"ticks": ticks, "readers": readers, "wall_s": wall, "ticks_per_s": ticks / wall, "all_acked": acked}


def main(argv: list[str] | None = None) -> int:
    """``read`` or ``publish TICKS READERS``."""
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["read"]:
        return run_node(FloorReader, READER_NODE)
    if args[:1] == ["publish"] and len(args) == 3 and all(a.isdigit() and int(a) >= 1 for a in args[1:]):
        print(json.dumps(publish(int(args[1]), int(args[2]))), flush=True)
        return 0
    print(
        "usage: python -m freefall_cli.transport_floor read | publish TICKS READERS (whole numbers >= 1)",
        file=sys.stderr,
    )
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
