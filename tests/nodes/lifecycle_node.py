"""Nodes run by ``freefall_common.ros.run_node_process`` as the rig's node processes are, for the life-cycle tests.

``python lifecycle_node.py idle``: a node that prints "spinning" from its first callback and then has nothing
to do; its executor would wait an hour between spins, so only the stop request can end the spin in time. As it
is destroyed it prints "destroyed" without flushing (the process's end must not lose it).
``python lifecycle_node.py raise``: a node whose timer raises ValueError("boom").
``python lifecycle_node.py monitor --ros-args ...``: freefall_monitor, its message handler raising.
"""

import sys

from rclpy.node import Node

from freefall_common import ros


class Idle(Node):
    """Says it spins, then waits."""

    def __init__(self) -> None:
        super().__init__("lifecycle_idle")
        self._timer = self.create_timer(0.01, self._first)

    def _first(self) -> None:
        self._timer.cancel()
        print("spinning", flush=True)

    def destroy_node(self) -> None:
        self.get_logger().info("destroying")  # rcutils' own stream (C stdio)
        print("destroyed")  # stdout is a file here: block-buffered
        super().destroy_node()


class Raises(Node):
    """A callback that fails."""

    def __init__(self) -> None:
        super().__init__("lifecycle_raises")
        self.create_timer(0.05, self._fail)

    def _fail(self) -> None:
        raise ValueError("boom")


def failing_monitor() -> Node:
    """The monitor, its handler of every taken message raising."""
    from freefall_monitor.monitor_node import MonitorNode

    def fail(self: MonitorNode, topic: str, data: bytes, sent_ns: int) -> None:
        raise ValueError(f"cannot handle {topic}")

    MonitorNode._on_message = fail  # type: ignore[method-assign]
    return MonitorNode()


if __name__ == "__main__":
    ros.NODE_SPIN_PERIOD = 3600.0  # s: a spin that waited for its timeout would outlast any test
    make = {"idle": Idle, "raise": Raises, "monitor": failing_monitor}[sys.argv[1]]
    ros.run_node_process(make, "lifecycle", sys.argv[2:])
