"""A minimal relay node for harness tests: republishes /test/ping (std_msgs/String) on /test/pong."""

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String


class Echo(Node):
    """Relays every ping as a pong."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("echo", **kwargs)
        self._pong = self.create_publisher(String, "/test/pong", 10)
        self.create_subscription(String, "/test/ping", self._pong.publish, 10)


def main() -> None:
    """Spin until SIGINT/SIGTERM."""
    rclpy.init()
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
