"""Names of the rig's public interface (``CONTRACT.md``): gear ids, topics, services, message types.

The one place these strings live; nodes, CLI, recorder and tests import them from here. No ROS import.
"""

# Gear ids, always in this order; also the joint names in /joint_states.
NOSE_GEAR = "nose_gear"
LEFT_MAIN_GEAR = "left_main_gear"
RIGHT_MAIN_GEAR = "right_main_gear"
GEAR_IDS: tuple[str, ...] = (NOSE_GEAR, LEFT_MAIN_GEAR, RIGHT_MAIN_GEAR)

SIM_NODE = "freefall_sim"
MONITOR_NODE = "freefall_monitor"

# Topics.
JOINT_STATES = "/joint_states"
RIG_STATE = "/freefall/state"
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
CMD_RELEASE = "/freefall/cmd/release"
CMD_FLIGHT_CONDITION = "/freefall/cmd/flight_condition"
CMD_FAULT = "/freefall/cmd/fault"
LOCK_EVENTS = "/freefall/monitor/lock_events"
REPORT = "/freefall/monitor/report"
INDICATION = "/freefall/indication"

# Services.
RESET = f"/{SIM_NODE}/reset"
STEP = f"/{SIM_NODE}/step"
RECORD = f"/{MONITOR_NODE}/record"

# ROS type names of each topic (as rosbag2 and rosbags spell them).
TOPIC_TYPES: dict[str, str] = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    RIG_STATE: "freefall_interfaces/msg/RigState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    CMD_RELEASE: "freefall_interfaces/msg/ReleaseCommand",
    CMD_FLIGHT_CONDITION: "freefall_interfaces/msg/FlightCondition",
    CMD_FAULT: "freefall_interfaces/msg/FaultCommand",
    LOCK_EVENTS: "freefall_interfaces/msg/LockEvent",
    REPORT: "freefall_interfaces/msg/ExtensionReport",
    INDICATION: "freefall_interfaces/msg/GearIndication",
}
