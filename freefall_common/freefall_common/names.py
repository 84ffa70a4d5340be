"""Names of the rig's public interface: nodes, topics, services, their message types, and the stepping modes.

The one place these strings live; nodes, clients, the recorder and the CLI import them from here. Every name is
relative, so ``--ros-args -r __ns:=/rig_a`` moves a whole rig into ``/rig_a/...`` and standard remapping works;
in the root namespace they resolve to the contract's names (``freefall/state`` -> ``/freefall/state``).
Services are private to their node (``~/reset``); a client in the rig's namespace calls them by
:func:`service_of` (``freefall_sim/reset``).
"""

from __future__ import annotations

# ROS domain ids go from 0 to this on Linux (above it, DDS's port arithmetic leaves the UDP port range).
MAX_DOMAIN_ID = 232


def domain_error(value: str | None) -> str | None:
    """Why ``value`` (ROS_DOMAIN_ID as set) names no ROS domain; None when it does, or is unset or empty (ROS's
    default domain)."""
    if not value:
        return None
    try:
        domain = int(value)
    except ValueError:
        domain = -1
    return None if 0 <= domain <= MAX_DOMAIN_ID else f"ROS_DOMAIN_ID={value!r}: a whole number 0..{MAX_DOMAIN_ID}"


SIM_NODE = "freefall_sim"
MONITOR_NODE = "freefall_monitor"
CONSOLE_NODE = "freefall_console"

# Topics.
JOINT_STATES = "joint_states"
RIG_STATE = "freefall/state"
CLOCK = "clock"
DIAGNOSTICS = "diagnostics"
CMD_RELEASE = "freefall/cmd/release"
CMD_FLIGHT_CONDITION = "freefall/cmd/flight_condition"
CMD_FAULT = "freefall/cmd/fault"
CMD_RESET = "freefall/cmd/reset"
LOCK_EVENTS = "freefall/monitor/lock_events"
REPORT = "freefall/monitor/report"
INDICATION = "freefall/indication"
HEARTBEAT = "freefall/heartbeat"
MARKERS = "freefall/markers"

# Services, as their node creates them.
RESET = "~/reset"
STEP = "~/step"
HOLD = "~/hold"
RECORD = "~/record"

# ROS type names of each topic (as rosbag2 and rosbags spell them).
TOPIC_TYPES: dict[str, str] = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    RIG_STATE: "freefall_interfaces/msg/RigState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    CMD_RELEASE: "freefall_interfaces/msg/ReleaseCommand",
    CMD_FLIGHT_CONDITION: "freefall_interfaces/msg/FlightCondition",
    CMD_FAULT: "freefall_interfaces/msg/FaultCommand",
    CMD_RESET: "freefall_interfaces/msg/ResetCommand",
    LOCK_EVENTS: "freefall_interfaces/msg/LockEvent",
    REPORT: "freefall_interfaces/msg/ExtensionReport",
    INDICATION: "freefall_interfaces/msg/GearIndication",
    HEARTBEAT: "freefall_interfaces/msg/SimHeartbeat",
    MARKERS: "visualization_msgs/msg/MarkerArray",
}

# How freefall_sim steps (its `mode` parameter): against the wall clock, back to back, or on request.
REALTIME, FAST, LOCKSTEP = "realtime", "fast", "lockstep"
MODES: tuple[str, ...] = (REALTIME, FAST, LOCKSTEP)

# The nodes' executables as (package, executable): what `ros2 run` and `freefall node sim|monitor` start.
EXECUTABLES: dict[str, tuple[str, str]] = {"sim": (SIM_NODE, "sim_node"), "monitor": (MONITOR_NODE, "monitor_node")}
# The operator console (not one of the rig's two nodes: `freefall console` starts it beside them).
CONSOLE_EXECUTABLE: tuple[str, str] = (CONSOLE_NODE, "console_node")


def service_of(node: str, private: str) -> str:
    """A node's private service (``~/reset``) as a client in the same namespace calls it (``freefall_sim/reset``)."""
    return f"{node}/{private.removeprefix('~/')}"


def absolute(name: str, namespace: str = "/") -> str:
    """A relative name resolved in ``namespace`` (``freefall/state`` in ``/rig_a`` -> ``/rig_a/freefall/state``)."""
    return name if name.startswith("/") else f"{namespace.rstrip('/')}/{name}"


def relative(topic: str, namespace: str = "/") -> str:
    """An absolute topic of ``namespace`` as the rig's relative name (the inverse of :func:`absolute`)."""
    prefix = namespace.rstrip("/") + "/"
    return topic.removeprefix(prefix) if topic.startswith(prefix) else topic
