"""What the rig's ROS nodes and clients share: stamp conversions and the console entry point's life cycle."""

from __future__ import annotations

import math
from collections.abc import Callable

import rclpy
from builtin_interfaces.msg import Time
from rclpy.executors import ExternalShutdownException


class StartupError(RuntimeError):
    """A node cannot start with these parameters (the message names the bad one)."""


def time_msg(seconds: float) -> Time:
    """``builtin_interfaces/Time`` of ``seconds``."""
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=min(int(round((seconds - sec) * 1e9)), 999_999_999))


def seconds_of(stamp: Time) -> float:
    """A ``builtin_interfaces/Time`` in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def run_node(make_node: Callable[[], object], label: str, args: list[str] | None = None) -> int:
    """Init rclpy, build the node, spin until SIGINT/SIGTERM, tear down. 2 when the node refuses to start."""
    rclpy.init(args=args)
    try:
        node = make_node()
    except StartupError as err:
        print(f"{label}: refusing to start: {err}", flush=True)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # a callback interrupted by the shutdown (SIGINT/SIGTERM) is not an error
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
