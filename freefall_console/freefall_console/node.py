"""``console_node``: the operator console, a ROS node (spun in its own thread) and its web server.

    console_node [--port N] [--ros-args -r __ns:=/rig_a ...]

Prints the page's address, serves until SIGINT or SIGTERM. The ROS side follows the rig in the node's
namespace on ROS_DOMAIN_ID; the web side listens on 127.0.0.1 only.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from freefall_common import names
from freefall_console.bridge import ConsoleBridge
from freefall_console.server import Console

DEFAULT_PORT = 8080
SPIN_TIMEOUT = 0.05  # s: how soon the ROS thread notices the shutdown


def parse(argv: list[str]) -> argparse.Namespace:
    """The console's own arguments (those before --ros-args)."""
    parser = argparse.ArgumentParser(prog="console_node", description="The freefall rig's operator console.")
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port on 127.0.0.1 (default {DEFAULT_PORT}; 0: any free)"
    )
    args = parser.parse_args(argv)
    if not 0 <= args.port <= 65535:
        parser.error(f"--port {args.port}: allowed 0..65535")
    return args


async def serve(bridge: ConsoleBridge, port: int) -> None:
    """Serve the console until SIGINT or SIGTERM."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    try:
        console = Console(bridge, port)
    except OSError as err:
        print(f"console: cannot listen on 127.0.0.1:{port} ({err.strerror}); choose another --port", flush=True)
        raise SystemExit(2) from None
    print(f"console: {console.url}", flush=True)
    await stop.wait()
    console.close()


def main(argv: list[str] | None = None) -> int:
    """Run the console; 0 after a signal, 2 when it cannot start."""
    all_args = sys.argv if argv is None else argv
    own = rclpy.utilities.remove_ros_args(all_args)[1:]
    args = parse(own)
    reason = names.domain_error(os.environ.get("ROS_DOMAIN_ID"))
    if reason:
        print(f"console: refusing to start: {reason}", flush=True)
        return 2
    rclpy.init(args=all_args, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    bridge = ConsoleBridge()
    executor = SingleThreadedExecutor()
    executor.add_node(bridge)
    spinning = threading.Event()
    spinning.set()

    def spin() -> None:
        try:
            while spinning.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=SPIN_TIMEOUT)
        except ExternalShutdownException:
            pass

    thread = threading.Thread(target=spin, name="ros", daemon=True)
    thread.start()
    try:
        asyncio.run(serve(bridge, args.port))
        return 0
    except SystemExit as exit_:
        return int(exit_.code or 0)
    finally:
        spinning.clear()
        thread.join(timeout=2.0)
        executor.shutdown()
        bridge.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
