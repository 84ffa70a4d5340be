"""The latency baseline of ``freefall bench node``: a node with the sim's command topics, reset service and
state topic that answers a release at once with a RigState showing the released gears IN_TRANSIT (no tick,
no model). The same client timing it against the same messages measures what rclpy and the DDS cost on their own.

Run as ``python -m freefall_cli.baseline_node`` on the bench's private domain.
"""

from __future__ import annotations

from rclpy.node import Node
from std_srvs.srv import Trigger

from freefall_common import names
from freefall_common.gears import GEAR_IDS
from freefall_common.ros import run_node
from freefall_interfaces.msg import (
    ActuatorHydraulics,
    FaultCommand,
    FlightCondition,
    GearState,
    ReleaseCommand,
    RigState,
)

UPLOCKED, IN_TRANSIT = 0, 1
STATE_PERIOD = 0.1  # s: a state now and then, so the client sees the node before any command


BASELINE_NODE = "freefall_bench_baseline"


class BaselineNode(Node):
    """Publishes a state at once on every release (those gears IN_TRANSIT) and on every reset (all UPLOCKED)."""

    def __init__(self) -> None:
        super().__init__(BASELINE_NODE)
        self._phases = dict.fromkeys(GEAR_IDS, UPLOCKED)
        self._state_pub = self.create_publisher(RigState, names.RIG_STATE, 10)
        self.create_subscription(ReleaseCommand, names.CMD_RELEASE, self._on_release, 10)
        self.create_subscription(FlightCondition, names.CMD_FLIGHT_CONDITION, lambda msg: None, 10)
        self.create_subscription(FaultCommand, names.CMD_FAULT, lambda msg: None, 10)
        self.create_service(Trigger, names.service_of(names.SIM_NODE, names.RESET), self._on_reset)  # as the sim's
        self.create_timer(STATE_PERIOD, self._publish)

    def _on_release(self, msg: ReleaseCommand) -> None:
        for gear_id in msg.gear_ids or GEAR_IDS:
            if gear_id in self._phases:
                self._phases[gear_id] = IN_TRANSIT
        self._publish()

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._phases = dict.fromkeys(GEAR_IDS, UPLOCKED)
        self._publish()
        response.success = True
        return response

    def _publish(self) -> None:
        state = RigState(gears=[GearState(gear_id=g, phase=phase) for g, phase in self._phases.items()])
        state.hydraulics.actuators = [ActuatorHydraulics(gear_id=g) for g in GEAR_IDS]
        state.header.stamp = self.get_clock().now().to_msg()
        self._state_pub.publish(state)


def main() -> int:
    """Console entry point of the baseline node."""
    return run_node(BaselineNode, "freefall_bench_baseline")


if __name__ == "__main__":
    raise SystemExit(main())
